"""The rig-file schema: every section and key, its type, unit, default and meaning, in one place.

The loader (:mod:`.load`) validates and reads files by it, :func:`~.save.save_rig` writes by
it, the docs page of the format is generated from it (``docs/_rigfile.py``), and
``tests/test_rigfile.py`` checks it against the dataclasses it builds: every field of each is a
key here or is listed, with its reason, as derived — so the Python API cannot gain a field that
the file format does not know.
"""

from dataclasses import dataclass, field

from ..components.actuators import Actuator
from ..components.friction import RIG_FRICTION_LAWS
from ..components.rig_form import default_of
from ..components.rotor import Rotor
from ..components.valves import VALVE_LAWS
from ..model.system import OPTIONAL_VALVES
from ..signals import MEASUREMENTS, VALVE_INPUTS

__all__ = ["KINDS", "PARTS", "REQUIRED", "SCHEMA", "Key", "Section", "reference", "section"]

#: The keys of a sampled controller's measurement chain (FeedbackController's options).
CHAIN = ("antialias", "quantization", "sensor_noise", "seed")

#: The default of a key that must be given.
REQUIRED = "required"

#: The kinds of value a key takes, as the docs name them.
KINDS = {
    "number": "number", "positive": "number > 0", "nonnegative": "number >= 0",
    "fraction": "number in [0, 1]", "positive_or_inf": 'number > 0 or "inf"',
    "integer": "integer", "boolean": "true or false", "choice": "string",
    "points": "[[speed, m_dot, dp], ...]", "pairs": "number or [[speed, value], ...]",
    "schedule": "number in [0, 1] or {time = [...], opening = [...]}",
    "speed_schedule": "number > 0 or {time = [...], speed = [...]}",
    "numbers": "[number, ...]", "matrix": "[[number, ...], ...]", "names": "[string, ...]",
    "setpoint": 'number, "equilibrium", or {measurement = number, ...}',
    "inline": "inline table", "positives": "{name = number > 0, ...}",
}


@dataclass(frozen=True)
class Key:
    """One key of a rig-file section.

    Parameters
    ----------
    name : str
        The key as written in the file.
    kind : str
        The kind of value (one of :data:`KINDS`).
    unit : str
        SI unit; ``1`` for fractions and ratios, ``""`` for names and flags.
    doc : str
        What it means (the docs page's text).
    default : object, default REQUIRED
        :data:`REQUIRED`, ``None`` for an optional key without a value, or the value.
    field : str, optional
        The field of a dataclass the section builds that the key stands for (``None``: the
        key is converted into one, or is an option).
    choices : tuple, optional
        The names a choice (or a list of names) may take.
    keys : tuple, optional
        The keys of an inline table.
    """

    name: str
    kind: str
    unit: str
    doc: str
    default: object = REQUIRED
    field: str | None = None
    choices: tuple = ()
    keys: tuple = ()


@dataclass(frozen=True)
class Section:
    """A section of a rig file.

    Parameters
    ----------
    name : str
        The section's name, ``[name]``.
    doc : str
        What it describes (the docs page's text).
    builds : tuple of str
        Names of the classes it builds: each of their fields is a key's ``field``, in
        ``derived``, or in :data:`PARTS` (a test checks it).
    keys : tuple of Key
        Its keys, in the order of the docs and of written files.
    required : bool, default False
        Whether a file must have it.
    derived : dict, optional
        Fields of the classes built that no key sets as given, with how they are obtained.
    variants : dict, optional
        The keys allowed for each value of the section's ``type`` key.
    one_of : tuple, optional
        Groups of alternative keys: at most one of each may be given (exactly one when none
        of them has a default).
    per_valve : bool, default False
        The section is a table of sub-tables by valve input (``[actuators.<input>]``).
    chain : bool, default False
        The section is an array of tables, one per element of a piping chain
        (``[[pipeline]]``).
    """

    name: str
    doc: str
    builds: tuple
    keys: tuple
    required: bool = False
    derived: dict = field(default_factory=dict)
    variants: dict = field(default_factory=dict)
    one_of: tuple = ()
    per_valve: bool = False
    chain: bool = False

    def key(self, name) -> Key:
        """The key called ``name``.

        Parameters
        ----------
        name : str
            A key of this section.
        """
        return next(k for k in self.keys if k.name == name)

    @property
    def names(self) -> tuple:
        """The names of the section's keys."""
        return tuple(k.name for k in self.keys)


def _form_keys(kind):
    """The keys of a component class that describes itself (``kind.rig_form``), each
    default the class's own."""
    return tuple(Key(key.name, key.check, key.unit, key.doc,
                     REQUIRED if key.required else default_of(kind, key.name), key.name)
                 for key in kind.rig_form.keys)


def _valve(name, doc, *, types=("iec", "square_root")):
    """A valve section: its law's ``type``, then each law's keys from its own rig-file form
    (defaults from the law's class)."""
    laws = [law for law in VALVE_LAWS if law.rig_form.kind in types]
    keys = [Key("type", "choice", "", "the valve law", REQUIRED, choices=types)]
    for law in laws:
        form = law.rig_form
        keys += [Key(key.name, key.check, key.unit, f"{key.doc} ({form.kind})",
                     REQUIRED if key.required else default_of(law, key.name), key.name,
                     choices=key.choices) for key in form.keys]
    return Section(name, doc, tuple(law.__name__ for law in VALVE_LAWS), tuple(keys),
                   required=name == "throttle", derived={"gas": "the [gas] section"},
                   variants={law.rig_form.kind: ("type", *(k.name for k in law.rig_form.keys))
                             for law in laws})


#: The keys of a transmission line ([line] and a chain's line elements).
def _friction_keys():
    """A line's friction keys, from the laws' own rig-file forms: the choice of law, then
    each law's keys (optional here: the loader asks for those the chosen law requires)."""
    forms = [law.rig_form for law in RIG_FRICTION_LAWS]
    named = ["steady (R alone, the paper's)", *(f"{form.kind} ({form.doc})" for form in forms)]
    choice = Key("friction", "choice", "", f"the friction law: {', '.join(named[:-1])} or "
                 f"{named[-1]}", "steady", choices=("steady", *(form.kind for form in forms)))
    users = {}  # each key, with the laws that take it
    for form in forms:
        for key in form.keys:
            users.setdefault(key.name, (key, []))[1].append(form.kind)
    return (choice, *(Key(key.name, key.check, key.unit,
                          f"{key.doc} (with {' or '.join(kinds)})", None)
                      for key, kinds in users.values()))


LINE_KEYS = (

    Key("length", "positive", "m", "L_p", REQUIRED, "length"),
    Key("area", "positive", "m²", "A_p", REQUIRED, "area"),
    Key("pressure", "positive", "Pa", "mean pressure: sets ρ_0 with the temperature", None),
    Key("temperature", "positive", "K", "mean temperature: sets c_0 and ρ_0", None),
    Key("density", "positive", "kg/m³", "ρ_0", None, "density"),
    Key("speed_of_sound", "positive", "m/s", "c_0", None, "speed_of_sound"),
    Key("resistance_per_length", "nonnegative", "kg/(m³·s)", "Table 2's R' (R = R' L/A)",
    None),
    Key("resistance", "nonnegative", "Pa·s/m³", "R, total", None, "resistance"),
    Key("kappa", "positive", "1", "κ of H's time constant κτ", 1.25, "kappa"),
    Key("omega_l_tau", "positive_or_inf", "1", "ω_l τ (the paper: 2; inf: no low-pass)",
    2.0),
    Key("omega_l", "positive_or_inf", "rad/s", "ω_l", None, "omega_l"),
    *_friction_keys(),
)
LINE_GROUPS = (("pressure", "density"), ("temperature", "speed_of_sound"),
               ("omega_l_tau", "omega_l"))
VOLUME_KEYS = (
    Key("volume", "positive", "m³", "V of a volume element", REQUIRED, "volume"),
    Key("sound_speed", "positive", "m/s", "c in a volume element (or its temperature)", None,
        "sound_speed"),
)


def _chain(name, doc):
    keys = (Key("type", "choice", "", "the element", REQUIRED, choices=("line", "volume")),
            *LINE_KEYS, *VOLUME_KEYS)
    line = tuple(k.name for k in (keys[0], *LINE_KEYS))
    return Section(name, doc, ("TransmissionLine", "Volume"), keys,
                   variants={"line": line, "volume": ("type", "volume", "temperature",
                                                      "sound_speed")},
                   one_of=(*LINE_GROUPS, ("temperature", "sound_speed")), chain=True,
                   derived={"friction": "from friction, viscosity, reynolds and diameter"})


SCHEMA = (
    Section("gas", "The working fluid (air by default).", ("Gas",), (
        Key("gas_constant", "positive", "J/(kg·K)", "specific gas constant R", 287.05,
            "gas_constant"),
        Key("gamma", "positive", "1", "ratio of specific heats γ", 1.4, "gamma"))),
    Section("ambient", "Suction and throttle exit.", ("CompressionSystem",), (
        Key("pressure", "positive", "Pa", "p_1", REQUIRED, "p_ambient"),), required=True),
    Section("duct", "The compressor duct.", ("CompressionSystem",), (
        Key("length", "positive", "m", "L_c", REQUIRED, "duct_length"),
        Key("area", "positive", "m²", "A_c", REQUIRED, "duct_area")), required=True),
    Section("plenum", "The plenum; give its temperature or its speed of sound (of the "
            "discharge gas).", ("CompressionSystem",), (
        Key("volume", "positive", "m³", "V_2; leave it out for a discharge line that ends in "
            "the throttle without a plenum (Sect. 3.3)", None, "plenum_volume"),
        Key("temperature", "positive", "K", "sets c_2 = √(γ R T)", None),
        Key("sound_speed", "positive", "m/s", "c_2", None, "sound_speed")),
        required=True, one_of=(("temperature", "sound_speed"),)),
    Section("compressor", "The compressor map: measured points (fitted as the paper's Fig. 3) "
            "or a Moore–Greitzer cubic.", ("CompressorMap", "SpeedLine", "CompressionSystem"), (
        Key("type", "choice", "", "how the map is given", "points",
            choices=("points", "moore_greitzer")),
        Key("points", "points", "rev/min, kg/s, Pa", "stable operating points, rows of "
            "(speed, ṁ, Δp_c)", REQUIRED, "points"),
        Key("shutoff_pressure", "pairs", "Pa", "Δp_0 at zero flow: per speed line, or one "
            "value at the lowest speed scaled ∝ N²", REQUIRED, "shutoff_pressure"),
        Key("degree", "integer", "1", "degree of each stable branch's polynomial", 3),
        Key("reverse_coefficient", "pairs", "Pa/(kg/s)²", "k_r of each line's reverse-flow "
            "branch, per speed line (default: the cubic's curvature)", None,
            "reverse_coefficient"),
        Key("extrapolate", "boolean", "", "scale the nearest line outside the measured speeds",
            False, "extrapolate"),
        Key("speed", "positive", "rev/min", "speed of the cubic (moore_greitzer)", REQUIRED,
            "speed"),
        Key("semi_height", "positive", "Pa", "H: the peak is Δp_0 + 2H (moore_greitzer)",
            REQUIRED),
        Key("semi_width", "positive", "kg/s", "W: the peak lies at 2W (moore_greitzer)",
            REQUIRED),
        Key("impeller_diameter", "positive", "m", "tip diameter, for Greitzer's B", None,
            "impeller_diameter")),
        required=True,
        variants={"points": ("type", "points", "shutoff_pressure", "degree",
                             "reverse_coefficient", "extrapolate", "impeller_diameter"),
                  "moore_greitzer": ("type", "speed", "shutoff_pressure", "semi_height",
                                     "semi_width", "impeller_diameter")},
        derived={"lines": "fitted from the points (or the cubic)",
                 "stable": "fitted", "peak_flow": "fitted", "peak_pressure": "fitted",
                 "max_flow": "the largest flow of the points", "cubic_stable": "the type"}),
    _valve("throttle", "Plenum to ambient."),
    _valve("bleed_valve", "Blow-off valve from the compressor outlet to ambient (optional); "
           "adds the input bleed_opening."),
    _valve("close_coupled_valve", "Loss in series with the compressor (optional); adds the "
           "input ccv_opening.", types=("square_root",)),
    _valve("recycle_valve", "Anti-surge recycle valve from the plenum back to the compressor "
           "inlet (optional; the [[suction_line]] must end in a volume there); adds the input "
           "recycle_opening."),
    Section("line", "The discharge line (omit it for the Greitzer model). Give pressure and "
            "temperature or density and speed_of_sound; resistance_per_length or resistance "
            "(optional with a friction law, which has its own); omega_l_tau or omega_l.",
            ("TransmissionLine",), LINE_KEYS, one_of=LINE_GROUPS,
            derived={"friction": "from friction, viscosity, reynolds and diameter"}),
    _chain("pipeline", "The discharge piping as a chain, compressor outlet to plenum, instead "
           "of [line]: one [[pipeline]] table per element, type = \"line\" (the keys of "
           "[line]) or \"volume\"."),
    _chain("suction_line", "Suction piping, inlet reservoir (p_1) to compressor inlet: one "
           "[[suction_line]] table per element, as [[pipeline]]."),
    Section("rotor", "A free spool (optional): the speed becomes a state, driven by the "
            "drive torque ([run] drive_torque), loaded by Gravdahl & Egeland's compressor "
            "torque σ r_2² ω ṁ (k_r times that per kg/s in reverse flow).", ("Rotor",),
            _form_keys(Rotor)),
    Section("actuators", "A valve's actuator, as [actuators.throttle_opening], "
            "[actuators.bleed_opening], [actuators.ccv_opening] or [actuators.recycle_opening] "
            "(optional: without one the "
            "valve follows its command at once).", ("Actuator",), _form_keys(Actuator),
            per_valve=True),
    Section("controller", "A feedback controller on one valve, u = bias + K (y - setpoint), "
            "or one computed at its samples: a P law on an estimator's estimate, LQG, offset-"
            "free MPC (optional; simulate runs the closed loop and writes the commands).",
            ("FeedbackController", "SurgeControlLine"), (
        Key("type", "choice", "", "the controller", REQUIRED,
            choices=("proportional", "pi", "lead_lag", "anti_surge", "state_space", "lqg",
                     "mpc")),
        Key("actuator", "choice", "", "the valve input it drives", "bleed_opening",
            choices=VALVE_INPUTS),
        Key("measurement", "choice", "", "the measured signal", REQUIRED,
            choices=MEASUREMENTS[:5]),
        Key("gain", "number", "opening per SI unit", "K (proportional, lead_lag)", REQUIRED),
        Key("kp", "number", "opening per SI unit", "proportional gain (pi, anti_surge)",
            REQUIRED),
        Key("ki", "number", "opening per SI unit·s", "integral gain (pi, anti_surge)",
            REQUIRED),
        Key("zero", "positive", "rad/s", "lead-lag zero", REQUIRED),
        Key("pole", "positive", "rad/s", "lead-lag pole", REQUIRED),
        Key("inputs", "names", "", "K's inputs, measurements (state_space)", REQUIRED,
            choices=MEASUREMENTS),
        Key("A", "matrix", "", "K's state matrix (state_space)", REQUIRED),
        Key("B", "matrix", "", "K's input matrix", REQUIRED),
        Key("C", "matrix", "", "K's output matrix", REQUIRED),
        Key("D", "matrix", "", "K's feedthrough", REQUIRED),
        Key("setpoint", "setpoint", "SI", 'y0; "equilibrium": the measurement at the run\'s '
            "equilibrium at t = 0 (state_space: a table by input)", "equilibrium",
            "setpoint"),
        Key("bias", "number", "1", "the opening commanded at zero deviation", 0.0, "bias"),
        Key("start_time", "nonnegative", "s", "active from this time", 0.0, "start_time"),
        Key("anti_windup", "boolean", "", "stop integrating while the command is beyond "
            "[0, 1] and pushing further", True, "anti_windup"),
        Key("sample_time", "positive", "s", "sampled controller: its sample period (the "
            "gains' design discretised by Tustin's method; state_space: A, B, C, D are the "
            "discrete x[k+1] = A x[k] + B e[k]); continuous if not given", None),
        Key("computation_delay", "nonnegative", "s", "sampled controller: from a sample to "
            "its command at the valve", 0.0, "computation_delay"),
        Key("antialias", "nonnegative", "s", "sampled controller: time constant of a "
            "first-order low-pass on each measurement (0: none)", 0.0, "antialias"),
        Key("quantization", "positives", "SI", "sampled controller: each measurement's "
            "resolution, by name", None, "quantization"),
        Key("sensor_noise", "positives", "SI", "sampled controller: each measurement's noise "
            "standard deviation, by name (white, seeded)", None, "sensor_noise"),
        Key("seed", "integer", "", "sampled controller: the sensor noise's random seed", 0,
            "seed"),
        Key("estimator", "inline", "", "proportional: the law acts on this estimator's "
            "estimate of measurement (sampled at sample_time, no flow sensor needed); lqg, mpc: "
            "their Kalman estimator", None, keys=(
                Key("type", "choice", "", "a Kalman filter of the linearised plant or the "
                    "circle-criterion mass-flow observer", "kalman",
                    choices=("kalman", "mass_flow_observer")),
                Key("measurements", "names", "", "kalman, lqg: the measured outputs", None,
                    choices=MEASUREMENTS[:5]),
                Key("process_noise", "positives", "SI² per sample", "kalman: variance of the "
                    "noise entering by each named plant input", None),
                Key("sensor_noise", "positives", "SI²", "kalman: variance of each "
                    "measurement's noise", None),
                Key("flow_noise", "positive", "(kg/s)²/s", "mass_flow_observer: the design's "
                    "duct noise (default 1e-2)", None),
                Key("line_noise", "positive", "Pa²/s", "mass_flow_observer: ... on the model "
                    "line's states (default 1)", None),
                Key("p_c_noise", "positive", "Pa²", "mass_flow_observer: ... on p_c (default 1)",
                    None),
                Key("p_2_rate_noise", "positive", "(Pa/s)²", "mass_flow_observer: ... on "
                    "dp_2/dt (default 1)", None))),
        Key("design_throttle", "fraction", "1", "with an estimator: the throttle opening of "
            "the equilibrium it (and an lqg or mpc) is designed at, at the run's speed and "
            "valve commands at t = 0 (default: the run's throttle at t = 0)", None),
        Key("weights", "positives", "per SI unit²", "lqg: the weight of each named output's "
            "deviation", REQUIRED),
        Key("valve_weight", "positive", "per opening²", "lqg: the command's weight", 1.0),
        Key("mpc", "inline", "", "mpc: the optimisation", REQUIRED, keys=(
            Key("horizon", "integer", "samples", "N predicted and optimised", REQUIRED),
            Key("bounds", "numbers", "1", "[low, high] of the command", None),
            Key("rate_limit", "positive", "1/s", "largest command change", None),
            Key("output_weight", "positive", "per SI unit²", "q of the measurement's distance "
                "from its set-point", REQUIRED),
            Key("input_weight", "positive", "per opening²", "ρ of the command's distance from "
                "its target", 1.0),
            Key("offset_noise", "positive", "SI² per sample", "variance of the measurement "
                "offset's random walk (default 1e-2 of the sensor's)", None))),
        Key("margin", "nonnegative", "1", "surge control line: relative flow margin to the "
            "surge line (anti_surge, or scl_deviation)", 0.1, "margin"),
        Key("surge_line_speeds", "numbers", "rev/min", "speeds at which this rig's surge line "
            "is computed for the control line (default: the map's speed lines)", None)),
        variants={"proportional": ("type", "actuator", "measurement", "gain", "setpoint", "bias",
                                   "start_time", "anti_windup", "sample_time",
                                   "computation_delay", *CHAIN, "estimator",
                                   "design_throttle"),
                  "pi": ("type", "actuator", "measurement", "kp", "ki", "setpoint", "bias",
                         "start_time", "anti_windup", "sample_time", "computation_delay",
                         *CHAIN),
                  "lead_lag": ("type", "actuator", "measurement", "gain", "zero", "pole",
                               "setpoint", "bias", "start_time", "anti_windup", "sample_time",
                               "computation_delay", *CHAIN),
                  "anti_surge": ("type", "actuator", "kp", "ki", "start_time", "anti_windup",
                                 "sample_time", "computation_delay", *CHAIN, "margin",
                                 "surge_line_speeds"),
                  "state_space": ("type", "actuator", "inputs", "A", "B", "C", "D", "setpoint",
                                  "bias", "start_time", "anti_windup", "sample_time",
                                  "computation_delay", *CHAIN, "margin",
                                  "surge_line_speeds"),
                  "lqg": ("type", "actuator", "sample_time", "start_time", "estimator",
                          "design_throttle", "weights", "valve_weight"),
                  "mpc": ("type", "actuator", "measurement", "sample_time", "start_time",
                          "setpoint", "estimator", "design_throttle", "mpc")},
        derived={"system": "from type and its gains (state_space: A, B, C, D, inputs)",
                 "control_line": "margin and surge_line_speeds",
                 "surge_line": "this rig's, at surge_line_speeds"}),
    Section("run", "The simulation.", ("RunSettings", "SwitchedCutoff"), (
        Key("t_final", "positive", "s", "end time", REQUIRED, "t_final"),
        Key("speed", "speed_schedule", "rev/min", "rotor speed (piecewise linear: its "
            "corners are tracked); with a [rotor], the speed at t = 0 (a number)", REQUIRED,
            "speed"),
        Key("drive_torque", "number", "N·m", "with a [rotor]: the drive torque τ_d (default: "
            "the one that holds speed at the equilibrium at t = 0)", None),
        Key("throttle_opening", "schedule", "1", "throttle command (piecewise linear: its "
            "corners are tracked)", REQUIRED, "throttle_opening"),
        Key("bleed_opening", "schedule", "1", "bleed valve command (with a [bleed_valve]; "
            "0, shut, if not given)", None),
        Key("ccv_opening", "schedule", "1", "close-coupled valve command (with a "
            "[close_coupled_valve]; 1, open, if not given)", None),
        Key("recycle_opening", "schedule", "1", "recycle valve command (with a "
            "[recycle_valve]; 0, shut, if not given)", None),
        Key("initial_state", "numbers", "kg/s, Pa", "start from [m_c, p_2] with the line in "
            "steady flow m_c (a kinked start; default: the equilibrium at t = 0)", None),
        Key("output_rate", "positive", "Hz", "output sampling rate", 256.0),
        Key("max_step", "positive", "s", "largest integration step", 2e-3),
        Key("pressure_dependent", "boolean", "", "the line follows p_c (paper §4)", False),
        Key("switched_cutoff", "inline", "", "ω_l τ switched by the flow's sign (paper §4)",
            None, keys=(Key("positive", "positive", "1", "ω_l τ in forward flow", REQUIRED,
                            "positive"),
                        Key("negative", "positive", "1", "ω_l τ in reverse flow", REQUIRED,
                            "negative"),
                        Key("hysteresis", "nonnegative", "kg/s", "of the switch", 0.05,
                            "hysteresis")))),
        required=True, derived={"options": "the keys after speed and throttle_opening"}),
)


#: Fields of the rig set by whole sections.
PARTS = {"CompressionSystem.compressor": "[compressor]",
         "CompressionSystem.throttle": "[throttle]",
         "CompressionSystem.pipeline": "[line] or [[pipeline]]", "CompressionSystem.gas": "[gas]",
         **{f"CompressionSystem.{name}": f"[{name}]" for name in OPTIONAL_VALVES},
         "CompressionSystem.actuators": "[actuators.<valve input>]",
         "CompressionSystem.rotor": "[rotor]",
         "CompressionSystem.suction_line": "[[suction_line]]",
         "CompressionSystem.sound_speed": "[plenum] sound_speed, or its temperature"}


def section(name) -> Section:
    """The section called ``name``.

    Parameters
    ----------
    name : str
        A section of :data:`SCHEMA`.
    """
    return next(s for s in SCHEMA if s.name == name)


def reference() -> str:
    """The rig-file format as reStructuredText: every section and key with its type, unit,
    default and meaning (the docs page "Rig files" is this text)."""
    out = ["Rig files", "=========", "",
           ".. This page is generated from compressor_control.config.schema.SCHEMA by "
           "docs/conf.py: edit the schema, not this text.", "",
           "A rig file is TOML: one table per section. Units are SI, speeds in rev/min; "
           "``1`` marks a fraction or a ratio. ``compressor-control check RIG.toml`` validates "
           "a file and prints what it describes; :func:`compressor_control.config.save_rig` "
           "writes one. ``examples/van_helvoirt_2007.toml`` (open loop) and "
           "``examples/anti_surge.toml`` (closed loop) are complete files.", ""]
    for sec in SCHEMA:
        title = (f"[{sec.name}.<valve input>]" if sec.per_valve else
                 f"[[{sec.name}]]" if sec.chain else f"[{sec.name}]")
        out += [title, "-" * len(title), "",
                sec.doc + (" Required." if sec.required else " Optional."), ""]
        if sec.variants:
            out += ["Keys by ``type``: " + "; ".join(
                f"``{kind}``: {', '.join(f'``{k}``' for k in keys if k != 'type')}"
                for kind, keys in sec.variants.items()) + ".", ""]
        for group in sec.one_of:
            out += [f"Give one of {' or '.join(f'``{k}``' for k in group)}"
                    + (" (where the element's type takes them)." if sec.chain else "."), ""]
        out += _key_table(sec.keys)
        for key in sec.keys:
            if key.kind == "inline":
                out += [f"``{key.name}`` takes the keys:", "", *_key_table(key.keys)]
    return "\n".join(out) + "\n"


def _key_table(keys):
    rows = [("key", "type", "unit", "default", "meaning")]
    for key in keys:
        default = _default_text(key.default)
        kind = KINDS[key.kind] + (f": {', '.join(map(repr, key.choices))}".replace("'", '"')
                                  if key.choices else "")
        rows.append((f"``{key.name}``", kind, key.unit or "—", default, key.doc))
    out = [".. list-table::", "   :header-rows: 1", "   :widths: 18 22 12 10 38", ""]
    for row in rows:
        out.append(f"   * - {row[0]}")
        out += [f"     - {cell}" for cell in row[1:]]
    return [*out, ""]


def _default_text(default):
    if default is None:
        return "—"
    if default == REQUIRED:
        return "required"
    if isinstance(default, bool):
        return "true" if default else "false"
    if default == float("inf"):
        return "inf"
    return repr(default).replace("'", '"')
