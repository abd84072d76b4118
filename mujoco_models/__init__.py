"""MuJoCo models built from the same descriptions as the reduced model, and their state read back in
the paper's conventions.

Modules: :mod:`.profiles` (named contact settings), :mod:`.single_body` (the Section V body),
:mod:`.biped` (the parametric biped), :mod:`.humanoid` (example-robot-data robots),
:mod:`.joints` (locking and driving joints), :mod:`.state` (readout and setting state),
:mod:`.calibration` (the measured error of each profile and lock), :mod:`.catalog` (named models
for ``testbed model``), :mod:`.render` (offscreen pictures). See ``docs/mujoco_models.md``.
"""
