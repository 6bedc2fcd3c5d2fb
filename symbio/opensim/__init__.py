"""Export of a symbio model to OpenSim (.osim) and OpenSim-side checks.

The ``opensim`` wheel bundles its own CasADi, so ``opensim`` and ``casadi`` cannot be
imported in one process (../shared/DESIGN.md). Nothing in this package imports casadi;
it needs only NumPy, ``opensim`` and :mod:`symbio.model`. Code that may already have
imported casadi (the CLI, the test suite) runs it in a subprocess::

    python -m symbio.opensim.export MODEL.toml OUT.osim [--muscle-kind KIND]

``opensim`` is imported lazily, inside the functions, so ``import symbio.opensim`` works
without it.
"""

__all__ = ["MUSCLE_KINDS", "export_osim", "osim_body_point"]


def __getattr__(name: str):  # lazy, so that ``python -m symbio.opensim.export`` runs cleanly
    if name in __all__:
        from symbio.opensim import export

        return getattr(export, name)
    raise AttributeError(name)
