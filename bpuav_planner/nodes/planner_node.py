"""The ``planner`` node: thin glue between the ROS topics and the planning core (README, node section).

Inputs are decoded by ``msg_adapters`` into an :class:`~bpuav_planner.nodes.inputs.InputStore`;
a complete, valid set becomes a plan request (``planning.request``) that the
:class:`~bpuav_planner.nodes.replanning.Replanner` optimises off the executor thread; the
newest plan is published latched (``path``, ``alternatives``, ``alternatives/objectives``)
and the state goes to ``status``. Callbacks catch only the documented input errors
(``AdapterError``, ``ScenarioError``, ``MissingInputError``; ``get_plan`` also ``PlanError`` and
``AlgorithmError``); the worker additionally reports whatever a plan raises. Bad input never
stops the node and never replaces the last good plan.

Threading: subscriptions and parameter callbacks share the default (mutually exclusive)
group, so inputs are handled in arrival order; ``get_plan`` is in a reentrant group and runs
its own optimisation without touching the published plan. ``_state_lock`` guards the
published plan and the status; it is never held while calling the replanner.
"""
import dataclasses
import sys
import threading
import time
from typing import Dict, NamedTuple, Optional, Sequence

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseArray, PoseStamped
from nav_msgs.msg import OccupancyGrid, Path
from nav_msgs.srv import GetPlan
from rcl_interfaces.msg import SetParametersResult
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.node import Node
from std_msgs.msg import Float64MultiArray, UInt32
from visualization_msgs.msg import MarkerArray

from bpuav_planner.algorithms import AlgorithmError
from bpuav_planner.model import Problem, Scenario, ScenarioError
from bpuav_planner.nodes.inputs import InputStore, MissingInputError
from bpuav_planner.nodes.parameters import NO_REPLAN, SPEC_BY_NAME, SPECS, descriptor, validate
from bpuav_planner.nodes.replanning import Replanner
from bpuav_planner.nodes.scenario_publisher import scenario_messages, scenario_meta
from bpuav_planner.nodes.topics import (ALTERNATIVES, GET_PLAN, GOAL, LATCHED, LAYER_TOPICS, OBJECTIVES, PATH,
                                        RELIABLE_VOLATILE, SELECT, START, STATUS, UHPS)
from bpuav_planner.nodes.usage import usage, wants_help
from bpuav_planner.planning.request import (PlannerSettings, base_scenario, build_problem_for, build_scenario)
from bpuav_planner.planning.solve import Plan, PlanError, alternatives_table, reselect, solve, track_table
from msg_adapters.alternatives import decode_selection, encode_markers, encode_objectives
from msg_adapters.diagnostics import PlannerStatus, encode_status
from msg_adapters.errors import AdapterError, SelectionError
from msg_adapters.grid import GridMeta, model_to_map
from msg_adapters.path import encode_path

INPUT_ERRORS = (AdapterError, ScenarioError, MissingInputError)


class PlanRequest(NamedTuple):
    """What the worker needs for one plan: the settings, the map frame and the model problem."""

    settings: PlannerSettings
    meta: GridMeta
    problem: Problem


def error_text(exc: BaseException) -> str:
    """``ErrorType: field: reason``, the form ``status`` and the log report errors in."""
    return f'{type(exc).__name__}: {exc}'


class PlannerNode(Node):
    """The biparty UAV path planner node (module docstring)."""

    def __init__(self, node_name: str = 'planner', **kwargs) -> None:
        super().__init__(node_name, **kwargs)
        self._state_lock = threading.RLock()
        self._inputs_lock = threading.Lock()
        self._store = InputStore()
        self._bases: Dict[str, Scenario] = {}
        self._plan: Optional[Plan] = None
        self._plan_generation = 0
        self._plan_meta: Optional[GridMeta] = None
        self._warm: Optional[np.ndarray] = None
        self.plans_published = 0
        self.outcome = threading.Event()  # set by every finished plan, good or failed (--once)
        # Registered before declaring so that values from a params file are validated too.
        self.add_on_set_parameters_callback(self._on_set_parameters)
        for spec in SPECS:
            self.declare_parameter(spec.name, spec.default, descriptor(spec))
        self.settings = PlannerSettings.from_values(self._values())
        self.add_post_set_parameters_callback(self._after_set_parameters)
        self._status = PlannerStatus(algorithm=self.settings.algorithm)

        self._pub_path = self.create_publisher(Path, PATH, LATCHED)
        self._pub_markers = self.create_publisher(MarkerArray, ALTERNATIVES, LATCHED)
        self._pub_objectives = self.create_publisher(Float64MultiArray, OBJECTIVES, LATCHED)
        self._pub_status = self.create_publisher(DiagnosticArray, STATUS, LATCHED)
        for name, topic in LAYER_TOPICS.items():
            self.create_subscription(OccupancyGrid, topic, lambda m, n=name: self._on_layer(n, m), LATCHED)
        # A transient_local subscription does not match a volatile publisher (RViz's goal tool).
        pose_qos = LATCHED if self.get_parameter('latched_poses').value else RELIABLE_VOLATILE
        self.create_subscription(PoseStamped, START, self._on_start, pose_qos)
        self.create_subscription(PoseStamped, GOAL, self._on_goal, pose_qos)
        self.create_subscription(PoseArray, UHPS, self._on_uhps, pose_qos)
        self.create_subscription(UInt32, SELECT, self._on_select, 10)
        self.create_service(GetPlan, GET_PLAN, self._on_get_plan, callback_group=ReentrantCallbackGroup())
        self._replanner = Replanner(self._run_plan, self._publish_plan, self._plan_failed, self._plan_started,
                                    self.settings.replan_debounce)
        self._publish_status()
        if self.settings.use_default_scenario:
            self._feed_default_scenario()

    # ---------------------------------------------------------------- parameters
    def _values(self) -> dict:
        return {s.name: self.get_parameter(s.name).value for s in SPECS}

    def _on_set_parameters(self, params) -> SetParametersResult:
        # While declaring, a not-yet-declared parameter takes its override (command line or params
        # file), not its default, so cross-field checks see the set the user actually gave.
        current = {s.name: s.default for s in SPECS}
        current.update({name: p.value for name, p in self._parameter_overrides.items() if name in SPEC_BY_NAME})
        current.update({s.name: self.get_parameter(s.name).value for s in SPECS if self.has_parameter(s.name)})
        reason = validate({p.name: p.value for p in params}, current)
        if reason:
            self.get_logger().warning(f'parameter rejected: {reason}')
        return SetParametersResult(successful=reason is None, reason=reason or '')

    def _after_set_parameters(self, params) -> None:
        names = {p.name for p in params}
        self.settings = PlannerSettings.from_values(self._values())
        self._replanner.debounce_s = self.settings.replan_debounce
        self._set_status(algorithm=self.settings.algorithm)
        if names - set(NO_REPLAN):
            self._inputs_changed()
        elif 'compromise_rule' in names:
            with self._state_lock:
                if self._plan is not None:
                    self._plan = reselect(self._plan, self.settings.compromise_rule)
                    self._publish_current(self._plan.compromise)

    # ---------------------------------------------------------------- inputs
    def _accept(self, put, *args) -> None:
        with self._inputs_lock:
            try:
                put(*args)
            except AdapterError as exc:
                self._reject(exc, invalidate=False)
                return
        self._inputs_changed()

    def _on_layer(self, name: str, msg: OccupancyGrid) -> None:
        self._accept(self._store.put_layer, name, msg, self.settings)

    def _on_start(self, msg: PoseStamped) -> None:
        self._accept(self._store.put_start, msg)

    def _on_goal(self, msg: PoseStamped) -> None:
        self._accept(self._store.put_goal, msg)

    def _on_uhps(self, msg: PoseArray) -> None:
        self._accept(self._store.put_uhps, msg)

    def _request(self, settings: PlannerSettings, start=None, goal=None) -> PlanRequest:
        with self._inputs_lock:
            meta, inputs = self._store.assemble(settings, start, goal)
        if settings.preset not in self._bases:
            self._bases[settings.preset] = base_scenario(settings)
        scn = build_scenario(self._bases[settings.preset], inputs, settings)
        return PlanRequest(settings, meta, build_problem_for(scn, settings))

    def _inputs_changed(self) -> None:
        try:
            request = self._request(self.settings)
        except MissingInputError as exc:
            self.get_logger().info(f'waiting: {exc}')
            self._set_status(last_error=error_text(exc))
            return
        except INPUT_ERRORS as exc:
            self._reject(exc, invalidate=True)
            return
        self._replanner.submit(request)

    def _reject(self, exc: BaseException, invalidate: bool) -> None:
        """Report a bad input; an invalid input *set* also cancels a plan of the older inputs."""
        if invalidate:
            self._replanner.invalidate()
        self.get_logger().error(error_text(exc))
        self._set_status(state='error', last_error=error_text(exc))

    def _feed_default_scenario(self) -> None:
        scn = base_scenario(self.settings)
        msgs = scenario_messages(scn, scenario_meta(scn), self.settings.scales)
        with self._inputs_lock:
            for name, topic in LAYER_TOPICS.items():
                self._store.put_layer(name, msgs[topic], self.settings)
            self._store.put_start(msgs[START])
            self._store.put_goal(msgs[GOAL])
            self._store.put_uhps(msgs[UHPS])
        self._inputs_changed()

    # ---------------------------------------------------------------- worker side
    def _run_plan(self, request: PlanRequest, should_stop) -> tuple:
        warm = self._warm if request.settings.warm_start else None
        return request, solve(request.problem, request.settings, should_stop, warm)

    def _plan_started(self, generation: int) -> None:
        self._set_status(state='planning', generation=generation)

    def _publish_plan(self, generation: int, result: tuple) -> None:
        request, plan = result
        with self._state_lock:
            self._plan, self._plan_meta, self._warm = plan, request.meta, plan.population
            self._plan_generation = generation
            self._publish_current(plan.compromise)
            self.plans_published += 1
            self._set_status(state='ok', algorithm=plan.algorithm, evaluations=plan.evaluations,
                             elapsed_s=round(plan.elapsed_s, 4), alternatives=len(plan.tracks),
                             selected=plan.compromise, generation=generation)
        self.get_logger().info(f'plan {generation}: {len(plan.tracks)} alternatives, compromise '
                               f'{plan.compromise}, {plan.evaluations} evaluations in {plan.elapsed_s:.3f} s')
        self.outcome.set()

    def _plan_failed(self, generation: int, exc: Exception) -> None:
        self.get_logger().error(f'plan {generation} failed: {error_text(exc)}')
        self._set_status(state='error', generation=generation, last_error=error_text(exc))
        self.outcome.set()

    # ---------------------------------------------------------------- outputs
    def _map_tracks(self) -> list:
        return [model_to_map(self._plan_meta, t) for t in self._plan.tracks]

    def _publish_current(self, selected: int) -> None:
        stamp = self.get_clock().now().to_msg()
        frame = self._plan_meta.frame_id
        tracks = self._map_tracks()
        self._pub_markers.publish(encode_markers(tracks, frame, self._plan.compromise, stamp))
        self._pub_objectives.publish(encode_objectives(self._plan.objectives, self._plan.labels))
        self._pub_path.publish(encode_path(tracks[selected], frame, stamp))
        self._set_status(selected=selected)

    def _on_select(self, msg: UInt32) -> None:
        with self._state_lock:
            try:
                i = decode_selection(msg, 0 if self._plan is None else len(self._plan.tracks))
            except SelectionError as exc:
                self._reject(exc, invalidate=False)
                return
            if self._replanner.generation != self._plan_generation:
                # The alternatives belong to older inputs: republishing one would be a stale path.
                self._reject(SelectionError('select_alternative', 'the inputs changed since the published plan; '
                                            'select again once the new plan is out'), invalidate=False)
                return
            tracks = self._map_tracks()
            self._pub_path.publish(encode_path(tracks[i], self._plan_meta.frame_id,
                                               self.get_clock().now().to_msg()))
            self._set_status(selected=i)

    def _set_status(self, **changes) -> None:
        with self._state_lock:
            self._status = dataclasses.replace(self._status, **changes)
            self._publish_status()

    def _publish_status(self) -> None:
        self._pub_status.publish(encode_status(self._status, self.get_name(), self.get_clock().now().to_msg()))

    @property
    def status(self) -> PlannerStatus:
        """The state last published on ``status``."""
        return self._status

    @property
    def plan(self) -> Optional[Plan]:
        """The last published plan (model frame), or None."""
        return self._plan

    @property
    def plan_meta(self) -> Optional[GridMeta]:
        """The map frame of the last published plan, or None."""
        return self._plan_meta

    # ---------------------------------------------------------------- service
    def _on_get_plan(self, request: GetPlan.Request, response: GetPlan.Response) -> GetPlan.Response:
        """Plan from ``request.start`` to ``request.goal`` on the current map and UHPs; publishes nothing."""
        settings = self.settings
        try:
            req = self._request(settings, request.start, request.goal)
            plan = solve(req.problem, settings)
        except INPUT_ERRORS + (PlanError, AlgorithmError) as exc:
            self.get_logger().warning(f'get_plan: {error_text(exc)}')
            self._set_status(last_error=f'get_plan: {error_text(exc)}')
            response.plan.header.frame_id = request.start.header.frame_id
            return response
        response.plan = encode_path(model_to_map(req.meta, plan.tracks[plan.compromise]), req.meta.frame_id,
                                    self.get_clock().now().to_msg())
        return response

    def destroy_node(self) -> None:
        """Stop the worker thread before the node goes."""
        self._replanner.close()
        super().destroy_node()


def print_plan(node: PlannerNode, out=None) -> None:
    """The published compromise path (map frame) and the table of alternatives (to ``out``, default stdout)."""
    out = sys.stdout if out is None else out
    plan = node.plan
    xyz = model_to_map(node.plan_meta, plan.tracks[node.status.selected])
    print(f'compromise path (alternative {node.status.selected}, {len(xyz)} waypoints, '
          f'frame {node.plan_meta.frame_id!r}; x y z in m):', file=out)
    print(track_table(xyz), file=out)
    print(f'{len(plan.tracks)} common-Pareto alternatives ({plan.algorithm}, {plan.evaluations} evaluations, '
          f'{plan.elapsed_s:.3f} s; * = compromise, rule {node.settings.compromise_rule}):', file=out)
    print(alternatives_table(plan.objectives, plan.labels, plan.compromise), file=out)


def spin_until(executor, predicate, timeout: float) -> bool:
    """Spin ``executor`` until ``predicate()`` or ``timeout`` seconds; returns ``predicate()``."""
    deadline = time.monotonic() + timeout
    while not predicate() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    return bool(predicate())


def main(args: Optional[Sequence[str]] = None) -> int:
    """Console script ``planner``; ``--once`` plans once, prints the plan and exits (0 on success)."""
    argv = list(sys.argv if args is None else args)
    if wants_help(argv):
        print(usage('planner', 'Biparty UAV path planner node (README, node section).',
                    ((s.name, s.default, s.description) for s in SPECS),
                    '[--once: plan once, print the plan, exit] '))
        return 0
    once = '--once' in argv
    argv = [a for a in argv if a != '--once']
    rclpy.init(args=argv)
    node, executor, code = None, MultiThreadedExecutor(), 0
    try:
        node = PlannerNode()
        executor.add_node(node)
        if once:
            spin_until(executor, node.outcome.is_set, timeout=600.0)
            if node.plan is None:
                print(f'no plan: {node.status.last_error or "timed out"}', file=sys.stderr)
                code = 1
            else:
                print_plan(node)
        else:
            executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        executor.shutdown()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return code


if __name__ == '__main__':
    sys.exit(main())
