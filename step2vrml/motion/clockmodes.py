"""The `--clocks` modes and each front end's default, with no imports: the gallery's manifest reader and the command lines check them before numpy is loaded.

"none" puts every track on the clip's TimeSensor; "shared" puts the joints'
eased moves on shared clocks (clocking.py, `Reduction.clocks`). A front end
takes the default of the command whose input it compiles: the gallery's
entries (kind step, sign, notation), the resident compiler's requests and
the author page (a STEP script: `compile`).
"""

CLOCK_MODES = ("none", "shared")
DEFAULT_CLOCKS = {"compile": "none", "sign": "shared", "notation": "shared"}  # command -> its --clocks default
