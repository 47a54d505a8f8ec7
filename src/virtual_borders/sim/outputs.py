"""Writing a trial's files: maps, border registry, Nav2 keepout mask, result.json, pictures.

Layout of the output folder::

    prior.yaml / prior.pgm              the prior (only for the built-in lab; a map file's own
                                        prior is referred to where it lies, never rewritten)
    posterior.yaml / posterior.pgm      the prior with the learned border merged in
    posterior.borders.json              the border registry (rebuilds the posterior from the prior)
    keepout_mask.yaml / .pgm            the learned border as a Nav2 keepout filter mask
    keepout_params.yaml                 the Nav2 filter servers' parameters for that mask
    result.json                         metrics, events, the learned border, the scenario echo
    result.png                          the picture
    teaching.gif                        the animation (when asked for and frames were kept)
"""

from __future__ import annotations

import json
from pathlib import Path

from ..core.border import Border
from ..io.atomic import atomic_write_text, ensure_dir
from ..io.mapfile import save_map
from ..io.nav2 import export_keepout_mask, write_keepout_filter_params
from ..io.registry import Registry, registry_path_for, save_registry
from .runner import TrialResult


def write_trial(
    result: TrialResult,
    out_dir: Path,
    created: float = 0.0,
    animation: bool = False,
    pictures: bool = True,
) -> dict[str, Path]:
    """Write the files listed in the module docstring into ``out_dir``; returns them by role.

    ``created``: the registry's time stamp for the learned border (seconds since the epoch; the
    caller reads the clock, the simulation only knows simulated time).
    """
    out = Path(out_dir)
    ensure_dir(out)
    files: dict[str, Path] = {}
    scenario = result.scenario
    if scenario.map_path is None:
        prior_path = save_map(result.prior, out / "prior.yaml")
        files["prior"] = prior_path
    else:
        prior_path = scenario.map_path
    files["posterior"] = save_map(result.posterior, out / "posterior.yaml")
    borders: list[Border] = []
    registry = Registry(prior=Path(prior_path), extra={"taught_by": "vborders simulate", "scenario": scenario.name})
    if result.border is not None:
        learned = result.border.replace(created=float(created), source="simulation")
        registry = registry.add(learned)
        borders = list(registry.borders)
    files["registry"] = save_registry(registry, registry_path_for(files["posterior"]))
    files["keepout_mask"] = export_keepout_mask(result.prior, borders, out / "keepout_mask.yaml")
    files["keepout_params"] = write_keepout_filter_params(out / "keepout_params.yaml", files["keepout_mask"].resolve())
    files["result"] = out / "result.json"
    atomic_write_text(files["result"], json.dumps(result.to_json(), indent=1) + "\n")
    if pictures:
        from .pictures import save_animation_gif, save_result_png

        files["picture"] = save_result_png(result, out / "result.png")
        if animation:
            gif = save_animation_gif(result, out / "teaching.gif")
            if gif is not None:
                files["animation"] = gif
    return files
