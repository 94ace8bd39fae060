"""The boundary between the pure core and a world.

:mod:`.ports` is the typed contract (vehicle state, autopilot commands, link messages,
frames, the mission plan, outcomes). The in-process simulator implements it in
:mod:`saliency_landing.sim`; adapters for real vehicles live beside :mod:`.ports` here.
"""
