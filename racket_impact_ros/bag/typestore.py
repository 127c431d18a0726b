"""The type store a bag's messages are decoded with: Jazzy's definitions, overridden by
the bag's embedded ones where those parse completely (service event topics included).
Used by ``racket_impact_ros.bag.reader``."""
from __future__ import annotations

from typing import TYPE_CHECKING, Callable, Dict, List, Sequence

from racket_impact_ros.bag.encodings import jazzy_typestore, normalize_typename
from racket_impact_ros.bag.storage import StorageFile

if TYPE_CHECKING:
    from rosbags.typesys.store import Typestore


def service_event_types(text: str, event_type: str, parse: Callable[[str, str], dict]) -> dict:
    """Types of a service event topic (``pkg/srv/Name_Event``) whose embedded
    definition is the .srv text (request ``---`` response), as the rosbag2
    recorder stores it: Name_Request, Name_Response and the Event wrapper
    (service_msgs/ServiceEventInfo info, Request[<=1] request, Response[<=1] response)."""
    lines = text.splitlines()
    try:
        cut = next(i for i, ln in enumerate(lines) if ln.strip() == '---')
    except StopIteration:
        return parse(text, event_type)
    base = event_type[:-len('_Event')]
    req, resp = '\n'.join(lines[:cut]) + '\n', '\n'.join(lines[cut + 1:]) + '\n'
    typs = {}
    typs.update(parse(req, f'{base}_Request'))
    typs.update(parse(resp, f'{base}_Response'))
    typs.update(parse(f'service_msgs/msg/ServiceEventInfo info\n{base}_Request[<=1] request\n'
                      f'{base}_Response[<=1] response\n', event_type))

    def fix(obj):   # the msg parser files pkg/srv/X under pkg/srv/msg/X
        if isinstance(obj, str):
            return obj.replace('/srv/msg/', '/srv/')
        if isinstance(obj, tuple):
            return tuple(fix(x) for x in obj)
        if isinstance(obj, list):
            return [fix(x) for x in obj]
        return obj
    return {fix(k): fix(v) for k, v in typs.items()}


def build_typestore(storages: Sequence[StorageFile], warnings: List[str]) -> Typestore:
    """Jazzy-based type store where the bag's embedded definitions win when they
    parse completely; broken embedded definitions are reported and skipped."""
    from rosbags.typesys import Stores, get_typestore, get_types_from_idl, get_types_from_msg
    jazzy = jazzy_typestore()
    embedded: Dict[str, tuple] = {}
    seen = set()
    for storage in storages:
        for c in storage.conns:
            if not c.msgdef_format or c.msgtype in seen:
                continue
            seen.add(c.msgtype)
            try:
                if c.msgdef_format == 'msg' and c.msgtype.endswith('_Event') and '/srv/' in c.msgtype:
                    typs = service_event_types(c.msgdef, c.msgtype, get_types_from_msg)
                elif c.msgdef_format == 'msg':
                    typs = get_types_from_msg(c.msgdef, c.msgtype)
                else:
                    typs = get_types_from_idl(c.msgdef)
            except Exception as exc:  # noqa: BLE001 - parser errors of several kinds
                warnings.append(f'embedded definition of {c.msgtype} does not parse ({type(exc).__name__}); '
                                'using the Jazzy definition')
                continue
            for k, v in typs.items():
                embedded.setdefault(normalize_typename(k), v)

    from rosbags.typesys.base import Nodetype

    def dep(desc):
        kind, arg = desc
        if kind == Nodetype.NAME:
            return arg
        if kind in (Nodetype.ARRAY, Nodetype.SEQUENCE):
            return dep(arg[0])
        return None

    def deps(fields) -> List[str]:
        return [d for _name, desc in fields if (d := dep(desc))]

    names = set(embedded) | set(jazzy.fielddefs)
    complete = {}
    for name, (consts, fields) in embedded.items():
        if all(normalize_typename(d) in names for d in deps(fields)):
            complete[name] = (consts, fields)
        else:
            warnings.append(f'embedded definition of {name} references unknown types; using the Jazzy definition')
    store = get_typestore(Stores.EMPTY)
    merged = dict(complete)
    for name, val in jazzy.fielddefs.items():
        merged.setdefault(name, val)
    try:
        store.register(merged)
    except Exception as exc:  # noqa: BLE001
        warnings.append(f'embedded definitions conflict ({exc}); using Jazzy definitions only')
        return jazzy
    return store
