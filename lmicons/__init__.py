"""lmicons: exactly re-checked certificates for the consensus of switched multi-agent systems.

A team of agents runs the protocol of Zheng, Ma and Wang ("Consensus of switched multi-agent
systems"): the network switches arbitrarily between CT modes ``dx/dt = -L_s x`` and DT modes
``x(k+1) = (I - h L_s) x(k)``. lmicons answers, with proofs anyone can re-check:

* :func:`certify` - does the network reach consensus under arbitrary switching at ``h``?
* :func:`max_certified_h` - the largest certified ``h``, bracketed;
* :func:`max_decay_rate` - the best certified decay rates at ``h``;
* :func:`find_counterexample` - a switching cycle that provably does not converge;
  :func:`best_cycle` - the fastest-growing cycle at ``h`` (spectrum-maximizing candidate);
  :func:`smallest_falsified_h` - ``h_fals``, the crossing of the best cycle found;
* :func:`simulate` / :func:`plot_simulation` - trajectories along a schedule, the paper's
  figures with ``V`` against the certified bound;
* :func:`analytic_bounds` - the paper's bounds and the closed forms, for comparison;
* ``sector=Sector(gamma1, gamma2)`` on the functions above - the paper's nonlinear protocol
  (Corollary 1), for every odd coupling in the sector (:mod:`lmicons.search.sector`);
* :func:`max_h_polytope` / :func:`polytope_certificate` - invariant-polytope certificates
  below a candidate cycle's crossing (the exact limit when the cycle is spectrum-maximizing);
* :func:`stochastic_certificate` - the bound ``h < 1/d_max`` with spanning trees;
* :func:`max_h_path_complete` / :func:`certify_path_complete` - path-complete (multiple
  quadratic) Lyapunov functions on De Bruijn graphs of order k, for the medium sizes where one
  quadratic is conservative (:mod:`lmicons.search.pathcomplete`);
* ``dwell=Dwell(K, tau)`` on the functions above, :func:`dwell_table`, :func:`min_dwell`,
  :func:`plot_dwell` -
  switching with dwell times: each DT graph held for at least ``K`` steps, each CT graph
  for at least ``tau`` (:mod:`lmicons.search.dwell`, :mod:`lmicons.search.dwelldecide`,
  :mod:`lmicons.search.dwelltable`);
* ``agent=Agent(A, B, K)`` on the functions above - agents with dynamics of their own
  (double integrators, general linear agents; Euler or sampled-data DT modes): one reduction
  to the disagreement family, then every question and certificate kind as for single
  integrators (:mod:`lmicons.model.agent`);
* :func:`certify_delay` / :func:`max_delay` - CT switching with a communication delay
  ``tau`` (``Delay(tau=..., structure="relative" | "neighbours")``): Lyapunov-Krasovskii
  certificates against single-mode counterexamples (:mod:`lmicons.search.delay`);
* :func:`check` / :func:`load_certificate` - re-prove a certificate with no solver;
* :func:`run_sweep` / :func:`load_study` / :func:`random_graph_set` - studies over many
  graph sets on Dask, resumable, with a summary by ``(n, m)``;
* :func:`export_certificate` / :func:`latex_table` / :func:`plot_ladder` /
  :func:`rate_curve` / :func:`plot_level_set` - a proof's matrices for NumPy, MATLAB or CSV,
  LaTeX tables, figures of a ``max-h`` run, of the rates against ``h`` and of a certificate's
  level set (:mod:`lmicons.reports`); :meth:`GraphSet.load` also reads CSV edge lists,
  GraphML and MATLAB files.

Examples
--------
>>> import lmicons
>>> gs = lmicons.GraphSet.example("paper-example-1")
>>> lmicons.certify(gs, "0.4056").verdict
<Verdict.CERTIFIED: 'certified'>
"""

from . import _start  # noqa: F401 - first: Ctrl-C during the imports of a command
from .counterexamples.bestcycle import BestCycle, best_cycle
from .counterexamples.cycles import CycleCheck, check_cycle
from .counterexamples.dwell import DwellCounterexample
from .counterexamples.falsify import find_counterexample, find_growing_product, smallest_falsified_h
from .counterexamples.hfals import FalsifiedH
from .counterexamples.smp import max_growth_product
from .delayresults import DelayCertifyResult, MaxDelayResult
from .errors import (
    AgentError,
    ArgumentError,
    CertificateError,
    DimensionError,
    GraphSetError,
    LmiconsError,
    LmiconsWarning,
    StudyError,
    SweepError,
)
from .model.agent import Agent
from .model.bounds import AnalyticBounds, analytic_bounds, nonlinear_protocol_bound
from .model.delay import Delay
from .model.dwell import Dwell
from .model.families import random_graph_set
from .model.graphs import GraphSet, example_names
from .model.sector import Coupling, Sector
from .proofs.complex_polytope import ComplexPolytopeCertificate
from .proofs.counterexample import Counterexample
from .proofs.delay import DelayCertificate
from .proofs.delay_root import DelayCounterexample
from .proofs.dwell import DwellCertificate
from .proofs.linear_sector import LinearSectorCertificate
from .proofs.pathcomplete import PathCompleteCertificate, de_bruijn
from .proofs.polynomial import PolynomialCertificate
from .proofs.polytope import PolytopeCertificate
from .proofs.quadratic import Certificate
from .proofs.registry import check, load_certificate
from .proofs.sector import SectorCertificate, SectorCounterexample
from .proofs.stochastic import StochasticCertificate, stochastic_certificate
from .proofs.verify import CheckResult
from .reports.export import CertificateMatrices, certificate_matrices, export_certificate
from .reports.ladderplot import plot_ladder
from .reports.latex import latex_table
from .reports.levelset import plot_level_set
from .reports.ratecurve import RateCurve, plot_rate_curve, rate_curve
from .results import (
    CertifyResult,
    DecayRateResult,
    DegreeStep,  # noqa: F401 - the former name of LadderStep, kept importable
    Disproof,
    FalsifyResult,
    LadderStep,
    MaxHResult,
    SearchStep,
    Verdict,
)
from .search.certify import certify
from .search.delay import certify_delay, max_delay
from .search.dwelltable import dwell_table, min_dwell
from .search.invariant_polytope import polytope_certificate
from .search.maxh import max_certified_h
from .search.pathcomplete import (
    PathCompleteResult,
    certify_path_complete,
    max_h_path_complete,
    min_kappa_path_complete,
)
from .search.polytope import PolytopeSearchResult, max_h_polytope
from .search.rates import max_decay_rate
from .simulation.dwellplot import plot_dwell
from .simulation.plot import plot_simulation
from .simulation.simulate import Schedule, Segment, SimulationResult, simulate
from .studies.study import Study, StudyRow, load_study
from .studies.sweep import SweepResult, read_table, run_sweep, sweep_report

__version__ = "0.1.0"

__all__ = [
    "Agent",
    "AgentError",
    "AnalyticBounds",
    "BestCycle",
    "ArgumentError",
    "Certificate",
    "CertificateError",
    "CertificateMatrices",
    "CertifyResult",
    "CheckResult",
    "Counterexample",
    "Coupling",
    "CycleCheck",
    "FalsifyResult",
    "DecayRateResult",
    "Delay",
    "DelayCertificate",
    "DelayCertifyResult",
    "DelayCounterexample",
    "DimensionError",
    "Disproof",
    "Dwell",
    "DwellCertificate",
    "DwellCounterexample",
    "FalsifiedH",
    "GraphSet",
    "GraphSetError",
    "LmiconsError",
    "LmiconsWarning",
    "MaxDelayResult",
    "MaxHResult",
    "PathCompleteCertificate",
    "PathCompleteResult",
    "PolynomialCertificate",
    "PolytopeCertificate",
    "ComplexPolytopeCertificate",
    "PolytopeSearchResult",
    "RateCurve",
    "LadderStep",
    "Schedule",
    "SearchStep",
    "LinearSectorCertificate",
    "Sector",
    "SectorCertificate",
    "SectorCounterexample",
    "Segment",
    "SimulationResult",
    "StochasticCertificate",
    "Study",
    "StudyError",
    "StudyRow",
    "SweepError",
    "SweepResult",
    "Verdict",
    "analytic_bounds",
    "best_cycle",
    "certify",
    "certify_delay",
    "certify_path_complete",
    "certificate_matrices",
    "check",
    "check_cycle",
    "de_bruijn",
    "dwell_table",
    "example_names",
    "export_certificate",
    "find_counterexample",
    "find_growing_product",
    "max_growth_product",
    "load_certificate",
    "latex_table",
    "load_study",
    "max_certified_h",
    "max_delay",
    "max_decay_rate",
    "max_h_polytope",
    "max_h_path_complete",
    "min_dwell",
    "min_kappa_path_complete",
    "nonlinear_protocol_bound",
    "plot_dwell",
    "plot_ladder",
    "plot_level_set",
    "plot_rate_curve",
    "plot_simulation",
    "polytope_certificate",
    "random_graph_set",
    "rate_curve",
    "read_table",
    "run_sweep",
    "simulate",
    "smallest_falsified_h",
    "stochastic_certificate",
    "sweep_report",
]
