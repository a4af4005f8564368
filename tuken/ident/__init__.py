"""Continuous-time identification by Poisson moment functionals (Chapter 4, Appendix A).

Public API (see each docstring):

* Poisson filters: :func:`poisson_filter_coefficients`, :func:`pmf_moments`,
  :class:`PoissonFilterChain`, :func:`derivative_moment`, :func:`step_moments`.
* Estimators: :class:`UDRLS` (Fortran ``rud``), :class:`CovarianceRLS` (Eq 5.32),
  :func:`batch_least_squares`, :func:`ydstie_forgetting` (Eqs 5.33-5.35, ``forget``),
  :func:`forget_listing`, :func:`recursive_els` (Eqs 4.21-4.24).
* Models and conversion: :data:`MODEL_STRUCTURES`, :func:`siso_regression`,
  :func:`miso_regression`, :func:`discretize`, :class:`DiscreteModel`,
  :func:`convert_listing`, :func:`tustin`.
* General records: :func:`identify` (any input, MISO, any ``(n, m)`` structure or a search,
  fixed or searched delay, automatic Poisson filter), :class:`Identification`,
  :func:`simulate`, :func:`choose_lam`; residual tests :func:`validate`, :class:`Validation`,
  :class:`IdentificationWarning`; structures :func:`resolve_structure`, :data:`PRESETS`.
* One-shot identification: :func:`identify_step`, :class:`StepIdentification`,
  :class:`Candidate`, :func:`step_record`.
* :func:`srivc` (refined instrumental variables), :func:`rivc` (refined IV with a Box-Jenkins
  noise model, offsets and initial states; :class:`NoiseModel`, :func:`fit_arma`,
  :func:`select_arma`), :class:`MISOEstimator` (streaming MISO
  estimator of the continuous adaptive regulator), :func:`table_4_2_experiment`,
  :func:`table_4_3_experiment`, :func:`monte_carlo` (Section 4.3.3).
"""
from ._checks import NoInformationError
from .candidates import Candidate, StepIdentification
from .discretize import (
                  DiscreteModel,
                  convert_listing,
                  discretize,
                  listing_roots,
                  sampled_step_response,
                  tustin,
                  zoh,
)
from .experiments import monte_carlo, table_4_2_experiment, table_4_3_experiment
from .identify import CRITERIA, DEFAULT_CRITERION, IDENTIFY_METHODS, Identification, choose_lam, identify
from .miso import EQ_4_35_THETA, MISOEstimator
from .models import (
                  MODEL_STRUCTURES,
                  PRESETS,
                  miso_regression,
                  n_params,
                  resolve_structure,
                  siso_regression,
                  structure_name,
                  structure_of,
)
from .pmf import (
                  PoissonFilterBank,
                  PoissonFilterChain,
                  derivative_moment,
                  pmf_moments,
                  pmf_moments_loop,
                  poisson_filter_coefficients,
                  step_moments,
)
from .rivc import OFFSETS, NoiseModel, RIVCResult, fit_arma, rivc, select_arma
from .rls import (
                  UDRLS,
                  CovarianceRLS,
                  ELSResult,
                  batch_least_squares,
                  forget_listing,
                  recursive_els,
                  ud_pack,
                  ydstie_forgetting,
)
from .search import METHODS, identify_step, step_record
from .srivc import SRIVCResult, simulate, srivc, srivc_step
from .validation import IdentificationWarning, Validation, validate

__all__ = [
    "PoissonFilterBank", "PoissonFilterChain", "derivative_moment", "pmf_moments", "pmf_moments_loop",
    "poisson_filter_coefficients", "step_moments",
    "CovarianceRLS", "ELSResult", "UDRLS", "batch_least_squares", "forget_listing", "recursive_els",
    "ud_pack", "ydstie_forgetting",
    "MODEL_STRUCTURES", "PRESETS", "miso_regression", "n_params", "resolve_structure", "siso_regression",
    "structure_name", "structure_of", "NoInformationError",
    "Identification", "identify", "choose_lam", "CRITERIA", "DEFAULT_CRITERION", "IDENTIFY_METHODS", "simulate",
    "Validation", "IdentificationWarning", "validate",
    "DiscreteModel", "convert_listing", "discretize", "listing_roots", "sampled_step_response", "tustin", "zoh",
    "Candidate", "StepIdentification", "METHODS", "identify_step", "step_record",
    "SRIVCResult", "srivc", "srivc_step", "EQ_4_35_THETA", "MISOEstimator",
    "NoiseModel", "RIVCResult", "fit_arma", "rivc", "select_arma", "OFFSETS",
    "monte_carlo", "table_4_2_experiment", "table_4_3_experiment",
]
