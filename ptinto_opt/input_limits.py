"""The input limits (docs/reliability.md, "Input limits"), each checked before anything is
allocated or computed, and how error messages quote what the user gave."""

from __future__ import annotations

MAX_COORD_M = 100_000.0  # [m] starts, goals and targets: |x|, |y| (PTINTO.md section 3)
MAX_TERRAIN_FILE_BYTES = 16 * 2**20  # holds 2000 x 2000 blocks of 3-digit heights
MAX_TERRAIN_BLOCKS = 4_000_000  # rows x columns of a terrain file or random terrain
MAX_TERRAIN_SIDE = int(MAX_COORD_M / 0.5)  # rows or columns: 100 km of 50 cm blocks
MAX_SEED_DIGITS = 20  # SEED of random:SEED
MAX_HEIGHT_CM = 10_000  # [cm] a block height (100 m, over 70 times the robot's height)
MAX_LIST_BYTES = 2**20  # a movement list file
MAX_PACES = 1_000_000  # N of walk and baseline, --paces: 100 km at 10 cm a pace
MAX_TRAJECTORY_BYTES = 32 * 2**20  # a trajectory CSV read by check, view, show, animate
MAX_TRAJECTORY_ROWS = 50_000  # its states (rows after the header)
MAX_TRAJECTORY_COORD_M = 2 * MAX_COORD_M  # [m] |x|, |y|, |z| of its body centres and feet
MIN_QUAT_NORM = 1e-6  # a body quaternion's norm: at least this to be normalised
MAX_SUMMARY_BYTES = 8 * 2**20  # a summary.json beside a trajectory CSV
MAX_SWEEP_JSON_BYTES = 4 * 2**20  # a sweep directory's sweep.json
MAX_SWEEP_CSV_BYTES = 256 * 2**20  # its sweep.csv: about a million rows
MAX_JSON_DEPTH = 32  # nesting of arrays and objects in any JSON file read
MAX_SURVEY_FILE_BYTES = 8 * 2**30  # a survey source (raster, cloud, array) on disk
MAX_SURVEY_SAMPLES = 2_000_000_000  # its raster samples or cloud points (read in windows)
MAX_SURVEY_BLOCKS = MAX_TERRAIN_BLOCKS  # the blocks a survey makes (1 km x 1 km is 4e6)
MAX_SURVEY_JSON_BYTES = 2**20  # a terrain.json or an array's JSON sidecar
SURVEY_WINDOW_SAMPLES = 4_000_000  # samples a raster window or cloud chunk holds at most
MAX_QUOTED = 40  # characters of the user's input repeated in a message


def quote(text: str) -> str:
    """``repr(text)``, cut after :data:`MAX_QUOTED` characters: one readable line even
    for a 5000-digit number."""
    if len(text) <= MAX_QUOTED:
        return repr(text)
    return f"{text[:MAX_QUOTED]!r}... ({len(text)} characters)"


def count_digits(token: str) -> int:
    """Significant digits of an unsigned ASCII integer token (``+`` and leading zeros
    dropped): compared with a limit's before ``int()``, which refuses over 4300."""
    return len(token.lstrip("+").lstrip("0"))


def shown(value: float, spec: str = "g") -> str:
    """``value`` formatted with ``spec`` for a message, without the sign of a zero it
    rounds to ("heading 0 deg", not "-0" or "-0.0")."""
    text = format(value, spec)
    return text[1:] if text.startswith("-") and not text.strip("-0.") else text
