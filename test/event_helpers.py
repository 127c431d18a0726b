"""Helpers shared by the pipeline tests (imported by the test modules in this folder)."""


def untimed(event: dict) -> dict:
    """An event record without its timings (processing time, the estimate's elapsed time),
    for comparing records made in different processes or orders."""
    event = dict(event, processing_time_s=None, processing_cpu_s=None)
    event['estimate'] = dict(event['estimate'], elapsed_s=None)
    return event
