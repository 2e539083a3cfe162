"""``reference``: the paper's real-time 3D multiple-human tracker (Nair et al. 2012), module by module.

Each module does one job of the paper's pipeline (its Fig. 1) and can be
switched off or replaced through its configuration, so the paper's
comparisons are ablations anyone can rerun:

| module | paper | job |
|---|---|---|
| `preprocess` | §3.1.1 | BGR -> HSV; dense optical flow (OpenCV DIS or Farneback, or none) |
| `occlusion` | §3.1.3, Eq. 1-3 | box vertices, their projections, far-to-near painting, visible fraction per target and camera |
| `appearance` | §3, §3.1.4 (Eq. 5) | H-S histograms from integral histograms, Bhattacharyya distance, reference updates from unoccluded views |
| `particle_filter` | §3, §3.1.4, Eq. 4, 10 | SIR filter bank on a shared particle budget, CWNA motion, systematic resampling, weighted mean, smoothing |
| `likelihood` | §3.1.4, Eq. 5-9 | colour and flow likelihoods over all cameras, weighted by visibility; modality fusion |
| `lighting` | §4.1-4.2 | lighting-condition classifier (SVM on V histograms) |

Background subtraction and the on-line detection (§3.1.2) are shared with
the baselines in ``mhbench.trackers.common``.
"""
