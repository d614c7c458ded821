"""Benchmark presets: image resolution, MVS resolution, and evaluation thresholds.

The paper's thresholds (0.02, 0.05, 0.075 m) belong to its 6000 x 4000 images; at a lower
resolution the ground sample distance grows by 6000 / width, and so do the thresholds here,
so that they keep meaning the same number of pixels. The report states the thresholds used.
"""
import copy

PAPER_THRESHOLDS_M = [0.02, 0.05, 0.075]
PAPER_WIDTH_PX = 6000

PRESETS = {
    # Minutes on 2 cores: what CI's end-to-end test runs on `tiny`.
    "quick": {"width": 600, "height": 400, "mvs_max_image_size": 600, "mvs_num_sources": 4},
    # The default: NY-1 (three planners, about 1100 images) in well under an hour on 2
    # cores. Images are rendered at 1500 x 1000 and reconstructed at 1000 x 667.
    "standard": {"width": 1500, "height": 1000, "mvs_max_image_size": 1000, "mvs_num_sources": 5},
    # The paper's images (the MVS at half their size).
    "paper": {"width": 6000, "height": 4000, "mvs_max_image_size": 3000, "mvs_num_sources": 5},
}


# `offsite mvs --options` for every preset: the loop scores fused.ply, so the COLMAP dense
# workspace (a second copy of every depth and normal map, for COLMAP's own stereo_fusion)
# is not written; that halves the disk a run needs (NY-1 standard: about 9 GB a planner
# with it). Run `offsite mvs` by hand on a job's render/ folder to get the workspace.
MVS_OPTIONS = {"write_workspace": False}


def preset(name):
    if name not in PRESETS:
        raise KeyError("unknown preset '%s' (choose from %s)" % (name, ", ".join(PRESETS)))
    p = copy.deepcopy(PRESETS[name])
    p.setdefault("mvs_options", copy.deepcopy(MVS_OPTIONS))
    p["name"] = name
    scale = PAPER_WIDTH_PX / float(p["width"])
    p["thresholds_m"] = [round(t * scale, 6) for t in PAPER_THRESHOLDS_M]
    p["threshold_scale"] = scale
    return p
