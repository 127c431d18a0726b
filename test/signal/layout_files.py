"""A sensor layout YAML file for tests: the default layout with some fields changed."""
import dataclasses

import yaml

from racket_impact_ros import config


def layout_file(tmp_path, name: str, **changes) -> str:
    """Path of a layout preset file under ``tmp_path`` holding one layout ``name``: the
    default layout with ``changes`` (SensorLayout field -> value)."""
    values = {k: v for k, v in dataclasses.asdict(config.resolve('layout')).items() if k != 'name'}
    values.update(changes)
    path = tmp_path / f'{name}.yaml'
    path.write_text(yaml.safe_dump({'/**': {'ros__parameters': {'layouts': {name: values}}}}))
    return str(path)
