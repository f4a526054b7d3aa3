"""One parser per table of a study file; :func:`mounttune.design.study.parse_study` runs them in order.

The flow (each parser validates its table and raises :class:`~mounttune.errors.InputError` on the
first problem; the later ones take what the earlier ones returned)::

    [car]            car.py        parse_car / parse_vehicle_car → the car (mount, seat), its label
    [road]           road.py       parse_road → OperatingPoint, ...
    objectives,      metrics.py    parse_objectives, parse_constraints → names, Constraint, ...;
    [constraints]                  then the metric checks (finite under the road, seat metrics need a seat)
    [variables]      variables.py  parse_variables / parse_vehicle_variables → Variable, ...
    [optimizer]      optimizer.py  parse_optimizer → the method and every optimiser's Settings
    [baselines]      baselines.py  parse_baselines → Baseline, ...
    [report]         report.py     parse_report_tolerance → the robustness box (DEFAULT_TOLERANCE)

``_common.py`` holds the shared validators (``keys``, ``table``, ``string``, ``integer``,
``number``). A table module imports only ``_common`` and other table modules, never
``design/study.py`` (which imports them all), so there are no import cycles; each dataclass lives
with its table. ``study.py`` keeps the ``Study``, the top-level keys, the seed and name rules and
the ``reference_point`` (a top-level key, not a table).
"""
