"""``reference``: the paper's real-time 3D multiple-human tracker (Nair et al. 2012).

Each module does one job of the paper's pipeline (its Fig. 1) and can be
switched off or replaced through its configuration, so the paper's
comparisons are ablations anyone can rerun:

- `preprocess` (§3.1.1): BGR -> HSV; dense optical flow (OpenCV DIS or
  Farneback, or none).
- `occlusion` (§3.1.3, Eq. 1-3): box vertices, their projections,
  far-to-near painting, the visible fraction of every target in every camera.
- `appearance` (§3, Eq. 5): H-S histograms from integral histograms, the
  Bhattacharyya distance, reference updates from unoccluded views only.
- `particle_filter` (§3, §3.1.4, Eq. 4, 10): SIR filters sharing one particle
  budget, CWNA motion, systematic resampling, weighted mean, smoothing.
- `likelihood` (§3.1.4, Eq. 5-9): colour and flow likelihoods over all
  cameras, views weighted by visibility; fusion of the two.
- `lighting` (§4.1-4.2): the lighting-condition classifier (SVM on V histograms).
- `background_update` (§4.3, Eq. 11-16): the light-change detector and the
  background rebuilt from the regions the targets expose.
- `fusion` (§4.4, Eq. 17-18): usability classes of colour and flow and the
  rule bank of modality weights.
- `light_change` (§4.3): per camera the background model kept fitting the
  light: plates, lighting classes, rebuilds, local masks.
- `association` (§3.1.2, §4.4): detections to filters, restarts, support,
  duplicates; `births` (§3.1.2): newcomers, candidates, new targets.
- `tracks`: the track table, one row per target, added and removed as one.
- `params` and `presets`: the parameter groups (``<group>__<field>`` keys)
  and the two configurations, ``paper`` and ``extended``.
- `trace`: the per-target rows of ``frame_trace_``.
- `tracker` (Fig. 1): `ReferenceTracker`, the plug-in ``reference`` that runs
  them all (docs/reference-tracker.md).

Background subtraction and the on-line detection (§3.1.2) are shared with
the baselines in ``mhbench.trackers.common``. Speed and accuracy of the
modules: ``benchmarks/reference_modules.py``.
"""
