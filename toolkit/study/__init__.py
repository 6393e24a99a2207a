"""The study layer: spec (schema, validation, line numbers), the resolved scenario, the model structures and their
registry, the stages, one synthetic experiment, the one estimation path and the scoring (docs/study.md).

Below it: the numeric core, ``simulate``, ``sensors``, ``milspec``; above it: ``report``, ``design``, ``pipeline``
and the CLI. This package file imports nothing, so importing one module of the study imports only what it needs.
"""
