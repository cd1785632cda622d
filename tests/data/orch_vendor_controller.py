"""A vendor controller exported with pythonfmu (another FMI exporter), with its own port names:
input ``meas``, output ``act``, parameters ``gain`` and ``setpoint``; act = gain*(setpoint - meas),
computed in do_step from the input at the start of the step."""

from pythonfmu import DefaultExperiment, Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability, Real


class VendorController(Fmi2Slave):
    author = "orchestrator tests"
    description = "Proportional controller with vendor port names"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.meas = 0.0
        self.act = 0.0
        self.gain = 1.0
        self.setpoint = 0.0
        self.default_experiment = DefaultExperiment(start_time=0.0, stop_time=1.0, step_size=0.005)
        self.register_variable(Real("meas", causality=Fmi2Causality.input))
        self.register_variable(Real("act", causality=Fmi2Causality.output, initial=Fmi2Initial.exact))
        self.register_variable(Real("gain", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))
        self.register_variable(Real("setpoint", causality=Fmi2Causality.parameter,
                                    variability=Fmi2Variability.tunable))

    def do_step(self, current_time, step_size):
        self.act = self.gain * (self.setpoint - self.meas)
        return True
