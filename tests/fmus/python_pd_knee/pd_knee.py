"""pd_knee's PD law (controller_src/pd_knee/model.c, the default rate_source 1) as a pythonfmu Co-Simulation FMU:
a controller from a foreign exporter, whose FMU state is saved, restored and serialized by pythonfmu's own
fmi2GetFMUstate/fmi2SetFMUstate/fmi2SerializeFMUstate (the orbit analysis needs them).

The prosthetic knee tracks the human knee function of Table I for the current domain: theta_swk^d(sigma) in domain
1 (HU, the prosthesis swings), theta_stk^d(sigma) in domain 2 (PR, standing on the prosthesis), sigma the phase
input. y = knee angle - theta^d(sigma); the command is -(kp * y + kd * ydot) with the domain's gains, clamped to
+-torque_limit. Each doStep samples the inputs at its start and outputs that sample's command. ydot is the backward
difference (y_k - y_(k-1)) / h of the sampled error, 0 when there is no previous sample to difference: at the first
step, after a change of domain, after a phase that decreased. During initialization the outputs are the command of
the initial inputs with zero rate, and state is 0 until the first doStep.

Only subject 3's knee functions are carried (the defaults of the coefficients below; ``subject`` is there so that a
scenario written for pd_knee.fmu, which sets subject: 3, drops this FMU in unchanged, and accepts 3 only). Ports,
causalities, types and units are pd_knee.fmu's; the velocity inputs of its rate_source 2 are left out.

The arithmetic is the C one operation for operation (the Table I functions as the casadi-generated
human_functions.c evaluates them, math.exp/cos/sin being the C library's), so the two FMUs give the same numbers
bit for bit.

Build: python -m pythonfmu build -f pd_knee.py -d DIR --handle-state --serialize-state --no-variable-step
(the state is a dict of numbers and flags, which pythonfmu serializes as JSON: exactly, floats written by repr).
"""

from __future__ import annotations

import math
from typing import Any, Dict
from xml.etree.ElementTree import Element, SubElement

from pythonfmu import DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real

STEP = 0.005  # s, 200 Hz, pd_knee's fixed step

# Table I, subject 3 (plant_src/biped/subjects.yaml, biped_subjects.c)
THETA_STK = (0.045, 16.738, 0.0, 0.894, 2.255, 0.0, -0.378)  # a1..a7
THETA_SWK = (-0.965, 0.179, 0.119, -0.274)  # a1..a4

# name -> BaseUnit exponents (pd_knee.fmu's UnitDefinitions)
UNITS = {
    "N.m": {"kg": "1", "m": "2", "s": "-2"},
    "N.m.s/rad": {"kg": "1", "m": "2", "s": "-1", "rad": "-1"},
    "N.m/rad": {"kg": "1", "m": "2", "s": "-2", "rad": "-1"},
    "rad": {"rad": "1"},
    "rad/s": {"s": "-1", "rad": "1"},
    "s": {"s": "1"},
}

# the controller's own state beside its variables: what fmi2GetFMUstate saves with them
INTERNAL = ("_has_previous", "_previous_domain", "_previous_phase", "_previous_error", "_initializing")


class _Attributed:
    """A pythonfmu variable whose type element carries the attributes pythonfmu does not write (unit, min, max)."""

    type_name = ""

    def __init__(self, name: str, type_attributes: Dict[str, Any] | None = None, **kwargs: Any) -> None:
        super().__init__(name, **kwargs)  # type: ignore[call-arg]
        self.type_attributes = type_attributes or {}

    def to_xml(self) -> Element:
        node = super().to_xml()  # type: ignore[misc]
        element = node.find(self.type_name)
        for key, value in self.type_attributes.items():
            element.set(key, value if isinstance(value, str) else repr(value))
        return node


class UnitReal(_Attributed, Real):
    type_name = "Real"


class RangedInteger(_Attributed, Integer):
    type_name = "Integer"


class PythonPdKnee(Fmi2Slave):
    author = "orchestrator tests"
    description = ("pd_knee's PD law (Sinnet, Zhao & Ames 2011, section IV) for subject 3, exported with pythonfmu: "
                   "-(kp * y + kd * ydot) on the Table I knee function of the domain, ydot the backward difference "
                   "of the sampled error (restarted at the first step, a domain change and a phase that decreased), "
                   "clamped to +-torque_limit; 200 Hz")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=2.0, step_size=STEP)
    log_categories = {**Fmi2Slave.log_categories, "logEvents": "Events: the rate restarts (domain change, phase reset)"}

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        # Fmi2Slave.__init__ sets these to None on the instance (pythonfmu 0.6 reads the instance's)
        self.author, self.description = PythonPdKnee.author, PythonPdKnee.description
        self.default_experiment = PythonPdKnee.default_experiment
        # inputs
        self.prosthesis_knee_angle = 0.0
        self.phase = 0.0
        self.domain = 1
        # outputs
        self.knee_torque_cmd = 0.0
        self.state = 0
        self.tracking_error = 0.0
        self.tracking_error_rate = 0.0
        # parameters
        self.subject = 3
        self.coefficients: Dict[str, float] = {}
        self.kp_hu, self.kd_hu, self.kp_pr, self.kd_pr = 300.0, 30.0, 1000.0, 30.0
        self.torque_limit = 1000.0
        # internal state
        self._has_previous = False
        self._previous_domain = 0
        self._previous_phase = 0.0
        self._previous_error = 0.0
        self._initializing = False

        out = Fmi2Causality.output
        self.register_variable(UnitReal("prosthesis_knee_angle", causality=Fmi2Causality.input,
                                        type_attributes={"unit": "rad"},
                                        description="Prosthetic knee angle (0 straight, negative in flexion)"))
        self.register_variable(UnitReal("phase", causality=Fmi2Causality.input, type_attributes={"unit": "s"},
                                        description="Phase variable sigma, the human functions' time (reset to 0 "
                                                    "at each impact)"))
        self.register_variable(RangedInteger("domain", causality=Fmi2Causality.input,
                                             variability=Fmi2Variability.discrete,
                                             type_attributes={"min": "1", "max": "2"},
                                             description="1 HU (standing on the human leg, the prosthesis swings), "
                                                         "2 PR (standing on the prosthesis)"))
        self.register_variable(UnitReal("knee_torque_cmd", causality=out, type_attributes={"unit": "N.m"},
                                        getter=lambda: self._output("knee_torque_cmd"),
                                        setter=lambda v: setattr(self, "knee_torque_cmd", v),
                                        description="Commanded knee torque -(kp * y + kd * ydot), saturated at "
                                                    "+-torque_limit (held over the step)"))
        self.register_variable(Integer("state", causality=out, variability=Fmi2Variability.discrete,
                                       getter=lambda: self._output("state"),
                                       setter=lambda v: setattr(self, "state", v),
                                       description="The domain the last sample acted on (1 HU, 2 PR); 0 before "
                                                   "the first step"))
        self.register_variable(UnitReal("tracking_error", causality=out, type_attributes={"unit": "rad"},
                                        getter=lambda: self._output("tracking_error"),
                                        setter=lambda v: setattr(self, "tracking_error", v),
                                        description="y = prosthesis_knee_angle - theta^d(phase) of the last sample"))
        self.register_variable(UnitReal("tracking_error_rate", causality=out, type_attributes={"unit": "rad/s"},
                                        getter=lambda: self._output("tracking_error_rate"),
                                        setter=lambda v: setattr(self, "tracking_error_rate", v),
                                        description="ydot: (y_k - y_(k-1)) / h, or 0 at the first step, after a "
                                                    "change of domain or a phase that decreased"))
        self.register_variable(RangedInteger("subject", causality=Fmi2Causality.parameter,
                                             variability=Fmi2Variability.fixed,
                                             type_attributes={"min": "3", "max": "3"},
                                             description="test subject of Table I: 3 only (its knee functions are "
                                                         "the coefficients' defaults)"))
        for function, values in (("theta_stk", THETA_STK), ("theta_swk", THETA_SWK)):
            for k, value in enumerate(values, start=1):
                name = f"human.{function}.a{k}"
                self.coefficients[name] = value
                self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                            variability=Fmi2Variability.fixed,
                                            getter=lambda n=name: self.coefficients[n],
                                            setter=lambda v, n=name: self.coefficients.__setitem__(n, float(v)),
                                            description=f"Table I, {function}^d, a{k} (subject 3's value)"),
                                       nested=False)
        for name, unit, text in (("kp_hu", "N.m/rad", "Proportional gain in domain 1 (HU, swing)"),
                                 ("kd_hu", "N.m.s/rad", "Derivative gain in domain 1 (HU, swing)"),
                                 ("kp_pr", "N.m/rad", "Proportional gain in domain 2 (PR, stance)"),
                                 ("kd_pr", "N.m.s/rad", "Derivative gain in domain 2 (PR, stance)"),
                                 ("torque_limit", "N.m", "The command is clamped to +-torque_limit")):
            self.register_variable(UnitReal(name, causality=Fmi2Causality.parameter,
                                            variability=Fmi2Variability.tunable,
                                            type_attributes={"unit": unit, "min": "0.0"}, description=text))

    # ---- the model description: units and initial unknowns, as pd_knee.fmu has them ----------------------------
    def to_xml(self, model_options: Dict[str, str] = dict()) -> Element:
        root = super().to_xml(model_options)
        units = Element("UnitDefinitions")
        for name, exponents in UNITS.items():
            SubElement(SubElement(units, "Unit", {"name": name}), "BaseUnit", exponents)
        root.insert(list(root).index(root.find("CoSimulation")) + 1, units)  # the schema's order
        structure = root.find("ModelStructure")
        outputs = structure.find("Outputs")
        if outputs is not None:  # the outputs are initial="calculated": they are initial unknowns
            initial = SubElement(structure, "InitialUnknowns")
            for unknown in outputs:
                SubElement(initial, "Unknown", dict(unknown.attrib))
        return root

    # ---- the law ------------------------------------------------------------------------------------------------
    def _desired(self, domain: int, sigma: float) -> float:
        """theta^d(sigma) of the domain's knee function, evaluated as human_functions.c does."""
        a = self.coefficients
        if domain == 1:  # a1 exp(-(t - a2)^2 / (2 a3^2)) + a4
            d = sigma - a["human.theta_swk.a2"]
            w = a["human.theta_swk.a3"]
            g = math.exp(-((d * d) / (2.0 * (w * w))))
            return a["human.theta_swk.a1"] * g + a["human.theta_swk.a4"]
        # exp(-a5 t) (a1 cos(a2 t + a3) + a4 sin(a2 t + a3)) + a6 t + a7
        e = math.exp(-(a["human.theta_stk.a5"] * sigma))
        arg = a["human.theta_stk.a2"] * sigma + a["human.theta_stk.a3"]
        c = a["human.theta_stk.a1"] * math.cos(arg) + a["human.theta_stk.a4"] * math.sin(arg)
        return e * c + a["human.theta_stk.a6"] * sigma + a["human.theta_stk.a7"]

    def _sample(self, h: float, rate_known: bool) -> None:
        """The command of the sampled inputs; rate_known False drops the difference term. Every output but state."""
        domain, sigma = int(self.domain), float(self.phase)
        if domain not in (1, 2):
            raise ValueError(f"domain {domain}: 1 (HU) or 2 (PR)")
        if not (math.isfinite(sigma) and math.isfinite(self.prosthesis_knee_angle)):
            raise ValueError(f"non-finite input: prosthesis_knee_angle {self.prosthesis_knee_angle}, phase {sigma}")
        theta_d = self._desired(domain, sigma)
        if not math.isfinite(theta_d):
            raise ValueError(f"the desired knee angle of domain {domain} is not finite at phase {sigma}")
        y = self.prosthesis_knee_angle - theta_d
        ydot = (y - self._previous_error) / h if rate_known else 0.0
        kp, kd = (self.kp_hu, self.kd_hu) if domain == 1 else (self.kp_pr, self.kd_pr)
        torque = -(kp * y + kd * ydot)
        limit = self.torque_limit
        self.knee_torque_cmd = min(max(torque, -limit), limit)
        self.tracking_error = y
        self.tracking_error_rate = ydot

    def _output(self, name: str) -> Any:
        # outputs change only in doStep; during initialization they follow the initial inputs with zero rate
        if self._initializing and self.coefficients["human.theta_swk.a3"] != 0.0:
            self.state = 0
            self._sample(0.0, False)
        return getattr(self, name)

    # ---- FMI -----------------------------------------------------------------------------------------------------
    def enter_initialization_mode(self) -> None:
        self._initializing = True

    def exit_initialization_mode(self) -> None:
        self._initializing = False
        if int(self.subject) != 3:
            raise ValueError(f"subject {self.subject}: this controller carries subject 3's knee functions only")
        if self.coefficients["human.theta_swk.a3"] == 0.0:
            raise ValueError("human.theta_swk.a3 (the swing-knee Gaussian's width) must not be 0")
        self._has_previous = False
        self._previous_domain = 0
        self._previous_phase = 0.0
        self._previous_error = 0.0
        self.state = 0
        self._sample(0.0, False)

    def do_step(self, current_time: float, step_size: float) -> bool:
        if abs(step_size - STEP) > 1e-9 * STEP:  # pd_knee's check (fmu_glue.c)
            raise ValueError(f"step {step_size!r} s: this FMU runs at its fixed step {STEP} s only")
        domain, sigma = int(self.domain), float(self.phase)
        # the difference needs a previous sample of the same domain and step (the phase did not restart)
        rate_known = self._has_previous and domain == self._previous_domain and sigma >= self._previous_phase
        if self._has_previous and domain != self._previous_domain:
            self.log(f"t = {current_time:.4f} s: domain {self._previous_domain} -> {domain} (rate restarts)",
                     category="logEvents")
        elif self._has_previous and not rate_known:
            self.log(f"t = {current_time:.4f} s: phase {self._previous_phase:g} -> {sigma:g} decreased "
                     "(rate restarts)", category="logEvents")
        self._sample(step_size, rate_known)
        self.state = domain
        self._has_previous = True
        self._previous_domain = domain
        self._previous_phase = sigma
        self._previous_error = self.tracking_error
        return True

    # ---- the FMU state: the variables (pythonfmu's own) and the controller's internal state ---------------------
    def _get_fmu_state(self) -> Dict[str, Any]:
        state = {var.name: var.getter() for var in self.vars.values()}
        state.update({name: getattr(self, name) for name in INTERNAL})
        return state  # a new dict of immutable values: what is saved cannot change after the call

    def _set_fmu_state(self, state: Dict[str, Any]) -> None:
        initializing = state.get("_initializing", False)
        self._initializing = False  # restore the stored outputs as they are, without recomputing them
        for var in self.vars.values():
            if var.setter is not None and var.name in state:
                var.setter(state[var.name])
        for name in INTERNAL:
            setattr(self, name, state[name])
        self._initializing = initializing
