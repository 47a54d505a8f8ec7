"""Writing a trial's files: the taught-map bundle (through the workspace), result.json, pictures.

Layout of the output folder::

    prior.yaml / prior.pgm              the prior (only for the built-in lab; a map file's own
                                        prior is referred to where it lies, never rewritten)
    posterior.yaml / posterior.pgm      the prior with the learned border merged in
    posterior.borders.json              the border registry (rebuilds the posterior from the prior)
    posterior_keepout.yaml / .pgm       the learned border as a Nav2 keepout filter mask
    posterior_keepout_params.yaml       the Nav2 filter servers' parameters for that mask
    result.json                         metrics, events, the learned border, the scenario echo
    result.png                          the picture
    teaching.gif                        the animation (when asked for and frames were kept)
"""

from __future__ import annotations

import json
from pathlib import Path

from ..io.atomic import atomic_write_text, ensure_dir
from ..io.workspace import Workspace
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
    posterior = out / "posterior.yaml"
    if scenario.map_path is None:
        ws = Workspace.in_memory(result.prior, posterior, prior_copy=out / "prior.yaml")
        files["prior"] = out / "prior.yaml"
    else:
        ws = Workspace.in_memory(result.prior, posterior, prior_path=Path(scenario.map_path), arg="argument --out")
    ws.annotate(taught_by="vborders simulate", scenario=scenario.name)
    if result.border is not None:
        ws.add(result.border.replace(created=float(created), source="simulation"))
    ws.save()
    paths = ws.paths
    assert paths is not None
    files.update(
        posterior=paths.posterior,
        registry=paths.registry,
        keepout_mask=paths.keepout,
        keepout_params=paths.keepout_params,
    )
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
