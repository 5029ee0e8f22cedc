"""Named, tuned SVIC settings per task and judgement: `SVICConfig.preset(name)`.

Each preset is a JSON file in `rl/svic/presets/` in the form `scripts/tune.py` writes
its best.json: `settings` (the `SVICConfig` fields the study chose, with its base
fields), `provenance` (the study, its judgement, tuning seeds, trials, date) and
`report` (the best settings re-run on report seeds apart from the tuning seeds), and
a one-line `description` of the task and judgement it is for. A new preset is a new
file: `scripts/tune.py ... --out RUN`, then RUN/best.json copied here under its name
with a description added. `SVICConfig()` stays the chapter's settings.

    config = SVICConfig.preset("chapter-a", max_trials=60)
    PRESETS["chapter-a"].provenance["tuning_seeds"]
"""

import dataclasses
import functools
import json
import pathlib
import re

from rl.common.seeds import seeds_as_text

FOLDER = pathlib.Path(__file__).resolve().parent / "presets"
_NAME = re.compile(r"[a-z][a-z0-9-]*\Z")


@dataclasses.dataclass(frozen=True)
class Preset:
    """One tuned setting: `settings`, the `SVICConfig` fields that differ from the
    chapter's; `provenance`, where they came from; `report`, their measurement on
    the report seeds; `description`, the task and judgement they are for."""

    name: str
    description: str
    settings: dict
    provenance: dict
    report: dict

    @classmethod
    def from_file(cls, path):
        path = pathlib.Path(path)
        data = json.loads(path.read_text())
        missing = {"description", "settings", "provenance", "report"} - set(data)
        if missing:
            raise ValueError(f"preset file {path.name} lacks {sorted(missing)}")
        for key in ("study", "judgement", "tuning_seeds", "trials", "date"):
            if key not in data["provenance"]:
                raise ValueError(f"preset file {path.name}'s provenance lacks {key!r}")
        return cls(path.stem, data["description"], data["settings"], data["provenance"],
                   data["report"])

    def tuning_seeds(self):
        """The tuning seeds as report text: runs of consecutive seeds as first–last,
        in the order the provenance lists them ("3200–3215, 116–163")."""
        return seeds_as_text(self.provenance["tuning_seeds"])


@functools.cache
def presets():
    """{name: Preset} of every file in `FOLDER`, by name."""
    found = {}
    for path in sorted(FOLDER.glob("*.json")):
        if not _NAME.match(path.stem):
            raise ValueError(f"preset file {path.name}: a name is lowercase letters, digits "
                             f"and '-'")
        found[path.stem] = Preset.from_file(path)
    return found


def preset(name):
    """The `Preset` called `name`; a ValueError names the known ones otherwise."""
    known = presets()
    if name not in known:
        raise ValueError(f"unknown SVIC preset {name!r}; known: {', '.join(known) or 'none'}")
    return known[name]
