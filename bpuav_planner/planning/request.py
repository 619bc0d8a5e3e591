"""From the latest inputs to a model :class:`~bpuav_planner.model.Scenario` and ``Problem``.

Pure: the node converts messages to :class:`PlanInputs` (``msg_adapters``), and everything
below is plain numpy and the model API, so a plan request is reproducible without ROS.
Invalid inputs surface as the model's ``ScenarioError`` (spec §1.7 fields, validated on
construction).
"""
import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Mapping, Tuple

import numpy as np

from bpuav_planner.model import Problem, Scenario, build_problem, load_preset

# The model's mass is in grams (spec §1.7, §3.2); the node's parameter is in kilograms.
GRAMS_PER_KG = 1000.0
# The parameter names objectives_efficiency / objectives_safety name the parties of case 0.
PARTY_NAMES = ('efficiency', 'safety')


@dataclass(frozen=True)
class PlannerSettings:
    """A typed snapshot of the planner parameters one plan is computed with (README, node section)."""

    algorithm: str
    variant: str
    preset: str
    case: int
    objectives_efficiency: Tuple[str, ...]
    objectives_safety: Tuple[str, ...]
    population: int
    evaluations: int
    seed: int
    max_turn_deg: float
    max_climb_deg: float
    max_altitude: float
    min_altitude: float
    uav_speed: float
    uav_mass: float
    scale_population: float
    scale_traffic: float
    scale_buildings: float
    compromise_rule: str
    replan_debounce: float
    warm_start: bool
    use_default_scenario: bool
    latched_poses: bool

    @classmethod
    def from_values(cls, values: Mapping[str, Any]) -> 'PlannerSettings':
        """Settings from a name -> value mapping holding every field."""
        kw = {f.name: values[f.name] for f in dataclasses.fields(cls)}
        for name in ('objectives_efficiency', 'objectives_safety'):
            kw[name] = tuple(kw[name])
        return cls(**kw)

    @property
    def scales(self) -> Mapping[str, float]:
        """Layer name -> physical units per OccupancyGrid unit."""
        return {'population': self.scale_population, 'traffic': self.scale_traffic,
                'buildings': self.scale_buildings}


@dataclass(frozen=True)
class PlanInputs:
    """The latest map, start, goal and UHPs, already in the model frame (spec §0.1, §2.4).

    Layers are ``[x, y]`` float arrays in physical units; ``start``/``goal`` are 0-based cells;
    ``uhps`` are (U, 3) model metres.
    """

    population: np.ndarray
    traffic: np.ndarray
    buildings: np.ndarray
    cell_size: float
    start: Tuple[int, int]
    goal: Tuple[int, int]
    uhps: np.ndarray


def inputs_from_scenario(scn: Scenario) -> PlanInputs:
    """The :class:`PlanInputs` a scenario describes (embedded default, scenario files)."""
    return PlanInputs(np.asarray(scn.population), np.asarray(scn.traffic), np.asarray(scn.buildings),
                      float(scn.cell_size), tuple(int(v) for v in scn.start), tuple(int(v) for v in scn.goal),
                      np.asarray(scn.uhps, dtype=np.float64).reshape(-1, 3))


def base_scenario(settings: PlannerSettings) -> Scenario:
    """The preset whose constants (spec §1.7) fill what the inputs and parameters do not set."""
    return load_preset(settings.preset)


def build_scenario(base: Scenario, inputs: PlanInputs, settings: PlannerSettings) -> Scenario:
    """``base`` with the inputs' map, endpoints and UHPs and the parameters' limits; validated by the model."""
    uav = dataclasses.replace(base.uav, v=float(settings.uav_speed), m=float(settings.uav_mass) * GRAMS_PER_KG)
    return base.replace(
        population=inputs.population, traffic=inputs.traffic, buildings=inputs.buildings,
        cell_size=float(inputs.cell_size), start=np.asarray(inputs.start, dtype=np.int64),
        goal=np.asarray(inputs.goal, dtype=np.int64), uhps=inputs.uhps,
        alpha_max=math.radians(settings.max_turn_deg), beta_max=math.radians(settings.max_climb_deg),
        min_altitude=float(settings.min_altitude), max_altitude=float(settings.max_altitude), uav=uav)


def build_problem_for(scn: Scenario, settings: PlannerSettings) -> Problem:
    """The model problem of ``settings``: a paper case (spec §3.3), or (case 0) the two objective lists."""
    if settings.case == 0:
        return build_problem(scn, objectives=[list(settings.objectives_efficiency),
                                              list(settings.objectives_safety)], party_names=PARTY_NAMES)
    return build_problem(scn, case=int(settings.case))
