"""The `--clocks` modes and each front end's default, importing only the diagnostics: the gallery's manifest reader and the command lines check them before numpy is loaded.

"none" puts every track on the clip's TimeSensor; "shared" puts the joints'
eased moves on shared clocks (clocking.py, `Reduction.clocks`). A front end
takes the default of the command whose input it compiles: the gallery's
entries (kind step, sign, notation), the resident compiler's requests and
the author page (a STEP script: `compile`).
"""

CLOCK_MODES = ("none", "shared")
DEFAULT_CLOCKS = {"compile": "none", "sign": "shared", "notation": "shared"}  # command -> its --clocks default


def check_clocks(value) -> None:
    """A StepError unless `value` is one of CLOCK_MODES: a request's or the author page's `clocks`."""
    from ..diagnostics import did_you_mean, fail  # noqa: PLC0415 - only a front end with a value asks

    if value not in CLOCK_MODES:
        raise fail(f"unknown clocks '{value}'{did_you_mean(str(value), CLOCK_MODES)}",
                   hint=f"one of {', '.join(CLOCK_MODES)}, or leave it out for the command's default")
