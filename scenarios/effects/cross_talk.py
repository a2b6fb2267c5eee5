"""A user-defined physical effect: voltage cross-talk between neighbouring actuators.

Each actuator also feels a fraction ``leak`` of its neighbours' voltages (shared electrodes,
a leaky driver). The effect is not in inchworm's library; defined here it joins the ranking
and the refit exactly like a built-in one::

    from inchworm import diagnostics as dg
    d = dg.diagnose("train.csv", "test.csv", extra_effects=[CrossTalk()])
"""

from inchworm import diagnostics as dg


class CrossTalk(dg.Effect):
    """Voltage cross-talk: ``V_k ← V_k + leak · (V_{k−1} + V_{k+1})``."""

    name = "cross_talk"
    summary = "each actuator feels a fraction of its neighbours' voltages"
    params = [dg.Param("leak", "1", prior=(-0.5, 0.5), plausible=0.05)]
    confusable_with = ["actuator_gain", "voltage_nonlinearity"]
    separating_experiment = "drive one actuator alone and watch its neighbours"

    def voltages(self, params, times, volts):
        """The voltages the actuators feel (shots × actuators), from the commanded ones."""
        out = volts.copy()
        out[:, 1:] += params[0] * volts[:, :-1]
        out[:, :-1] += params[0] * volts[:, 1:]
        return out
