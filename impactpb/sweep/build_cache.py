"""A worker's cache of built experiments: one build per config but the initial state.

Building an experiment loads the robot, designs the reference (and its condition constants)
and checks the controller, which costs far more than a short run; none of it depends on the
``initial`` section. :func:`built_for` builds a point's experiment once per distinct rest of
the config and, for the next point with the same rest, only makes its initial state
(:func:`~impactpb.config.build_initial.build_initial_state`, checked outside the surface):
the result is the build :meth:`~impactpb.config.Experiment.build` would give. The cache
lives in the worker process and keeps the last :data:`CACHE_SIZE` builds.
"""

from __future__ import annotations

import dataclasses
import json
from collections import OrderedDict
from typing import Any

__all__ = ["CACHE_SIZE", "built_for", "config_without_initial"]

CACHE_SIZE = 8
"""Builds a worker keeps."""

_cache: OrderedDict[str, Any] = OrderedDict()


def config_without_initial(exp: Any) -> str:
    """The resolved config of ``exp`` without its ``initial`` section, as a key."""
    data = exp.to_dict()
    data.pop("initial", None)
    return json.dumps(data, sort_keys=True, default=str)


def built_for(exp: Any) -> Any:
    """The built experiment of ``exp``, reusing a cached build of the same rest of config.

    Raises:
        InputError: As :meth:`~impactpb.config.Experiment.build` (a bad config, an initial
            tip inside the surface, ...).
    """
    from impactpb.config.build_initial import build_initial_state, initial_tip_distance

    key = config_without_initial(exp)
    cached = _cache.get(key)
    if cached is None:
        built = exp.build()
        _cache[key] = built
        while len(_cache) > CACHE_SIZE:
            _cache.popitem(last=False)
        return built
    _cache.move_to_end(key)
    initial = build_initial_state(exp.config, cached.reference, cached.n)
    distance = initial_tip_distance(cached.plant, initial, exp.config.initial, {})
    return dataclasses.replace(cached, experiment=exp, initial=initial,
                               initial_distance=distance)
