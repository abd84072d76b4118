"""Validation: runs the reduced model and MuJoCo on the same case and compares them. The only
package that imports both :mod:`reduced_model` and :mod:`mujoco_models`.

* :mod:`.cases` (case files) and :mod:`.kinds` (one module per case kind, registered by name);
  :mod:`.compare`, :mod:`.impacts`, :mod:`.metrics` (the comparisons and their measures);
  :mod:`.calibration` (the measured error of each contact profile);
* studies: :mod:`.convergence`, :mod:`.section5`, :mod:`.walking`, :mod:`.bench`,
  :mod:`.studies` (parameter studies on Dask);
* :mod:`.figures` (every figure, drawn from the tables the computations return) and
  :mod:`.report` (sections, markdown, HTML, provenance, ``build_report``);
* :mod:`.cli` and :mod:`.commands` (the ``testbed`` command; each subcommand a thin wrapper).
"""
