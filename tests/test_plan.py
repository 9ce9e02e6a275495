"""The run plan (plan/runs.py, plan/strains.py, plan/schedule.py) tested
directly: which runs each figure needs, which run each starts from, their
replicas and strains, and the critical path of dependent runs. No Snakemake:
the workflow turns exactly these scenes into paths (figure_runs.smk)."""
import copy
import math
from pathlib import Path

import pytest
import yaml

from figures import spec as figure_spec
from plan import runs, schedule, strains
from plan.runs import Scene
from plan.scale import Scale

REPO = Path(__file__).resolve().parents[1]
CONFIG = yaml.safe_load((REPO / "config.yaml").read_text())
INF = math.inf


def scale(name="quick", **changes):
    settings = copy.deepcopy(CONFIG["scales"][name])
    settings.update(changes)
    return Scale.from_settings(name, settings)


def quick_phi_J(alpha):
    """The quick scale's phi_J: configured for 1.00 and 1.02, else as if the
    scan had found 0.693 (not a scan density)."""
    return scale().configured_phi_J(alpha) or 0.693


# ---- the scale


def test_the_scale_reads_its_settings_sorted_and_typed():
    quick = scale()
    assert quick.rates == (1e-4, 2e-4, 5e-4, 1e-3, 2e-3, 5e-3, 1e-2)
    assert quick.sweep_rates == (1e-4, 1e-3, 1e-2)
    assert quick.scan_rates == (1e-3, 2e-3, 5e-3, 1e-2)
    assert quick.configured_phi_J(1.02) == 0.652 and quick.configured_phi_J(1.5) is None
    assert quick.replicas == {"ladder": 1, "wz": 1, "sweeps": 1, "scans": 1}
    assert scale(replicas={"wz": 4}).replicas_of("wz") == 4
    assert scale(replicas={"wz": 4}).replicas_of("ladder") == 1


# ---- the scenes of each figure


def test_each_figure_asks_for_the_runs_docs_figures_md_gives_it():
    quick = scale()
    count = {f: len(runs.figure_scenes(quick, f, quick_phi_J)) for f in figure_spec.FIGURES}
    phis, dense4 = 9, len(figure_spec.densities_from("fig4", quick.phis))
    assert count["fig2"] == 2 * phis * 3                         # lowest, middle, top rate
    assert count["fig3"] == 2 * phis * 3 + 7                     # sweeps + ladder of 1.02
    assert count["fig4"] == dense4 * 1 + dense4 * 3              # spheres at one rate
    assert count["fig5"] == count["fig6"] == 4 * 7               # every alpha's ladder
    assert count["fig8"] == 2 * 7
    assert count["fig9"] == 2 * 7 + 2 * 7                        # at phi_J and at 0.648
    assert count["fig11"] == 4 * 7 + 3 * 7                       # and alphas_wz at N_large
    fig8 = runs.figure_scenes(quick, "fig8", quick_phi_J)
    assert {(s.alpha, s.phi) for s in fig8} == {(1.0, 0.648), (1.02, 0.652)}
    large = [s for s in runs.figure_scenes(quick, "fig11", quick_phi_J) if s.N == 512]
    assert sorted({s.alpha for s in large}) == [1.02, 1.5, 2.0]
    assert {s.phi for s in large if s.alpha == 1.5} == {0.693}
    capped = [s for s in runs.figure_scenes(quick, "fig7", quick_phi_J) if s.mu == 0.1]
    assert capped and {s.alpha for s in capped} == {1.02}
    with pytest.raises(ValueError, match="unknown figure"):
        runs.figure_scenes(quick, "fig12", quick_phi_J)


def test_the_scans_and_the_spheres_reference_densities():
    quick = scale()
    assert runs.phi_J_scan_scenes(quick, 1.02) == []              # configured
    scan = runs.phi_J_scan_scenes(quick, 1.5)
    spheres = [s for s in scan if s.alpha == 1.0]
    assert len(scan) - len(spheres) == 7 * 4                     # phi_scan x scan rates
    assert {s.phi for s in spheres} == set(quick.phis) | {0.648}
    assert {s.gammadot for s in scan} == set(quick.scan_rates)
    assert runs.scanned_alphas(quick) == [1.5, 2.0]


def test_the_workstation_determines_phi_J_of_alpha_1_02():
    """Where the scans reach the rates at which alpha = 1.02 differs from
    spheres (workstation: 1e-5 to 1e-4), phi_J(1.02) is determined by the
    study's recipe, on a scan whose densities bracket the study's 0.652;
    the spheres' stays configured (the reference of the recipe)."""
    workstation = scale("workstation")
    assert workstation.configured_phi_J(1.0) == 0.648
    assert workstation.configured_phi_J(1.02) is None
    assert 1.02 in runs.scanned_alphas(workstation)
    scan = [s for s in runs.phi_J_scan_scenes(workstation, 1.02) if s.alpha == 1.02]
    assert min(s.phi for s in scan) < 0.652 < max(s.phi for s in scan)
    assert CONFIG["scales"]["workstation"]["cost"]["phi"] == 0.652
    for name in ("smoke", "quick", "paper"):
        assert scale(name).configured_phi_J(1.02) == 0.652, name


def test_the_plan_is_closed_under_its_chains():
    """Every run a run starts from is itself a run of the scale, and all
    runs of a scene have distinct rates."""
    quick = scale()
    every = runs.all_scenes(quick, quick_phi_J)
    assert len(every) == len(set(every))
    assert runs.with_chains(quick, every) == every


# ---- chains and warm-ups


@pytest.mark.parametrize("scene, parent", [
    pytest.param(Scene(1.02, 0.652, 1e-4, N=256), 2e-4, id="ladder"),
    pytest.param(Scene(1.02, 0.652, 1e-2, N=256), None, id="top-of-ladder"),
    pytest.param(Scene(1.02, 0.50, 1e-3, N=256), 1e-2, id="sweep-skips-ladder-rates"),
    # the spheres' sweep densities are also the reference of the scans
    pytest.param(Scene(1.0, 0.50, 1e-3, N=256), 2e-3, id="sphere-sweep-with-scan-rates"),
    pytest.param(Scene(1.02, 0.60, 1e-4, 0.1, 256), 1e-3, id="capped-sweep"),
    pytest.param(Scene(1.5, 0.70, 1e-3, N=256), 2e-3, id="scan"),
    pytest.param(Scene(1.5, 0.70, 1e-2, N=256), None, id="top-of-scan"),
    # a determined phi_J that falls on a scan density: the ladder below the
    # scan rates continues the scan's chain
    pytest.param(Scene(1.5, 0.70, 1e-4, N=256), 2e-4, id="ladder-on-a-scan-density"),
    pytest.param(Scene(2.0, 0.693, 5e-4, N=512), 1e-3, id="large-N"),
])
def test_a_run_starts_from_the_next_higher_rate_of_its_scene(scene, parent):
    quick = scale()
    found = runs.chain_parent(quick, scene)
    assert (found is None) == (parent is None)
    if parent is not None:
        assert found == scene.at_rate(parent)
        assert runs.warmup_strain(quick, scene) == quick.warmup_strain_chained == 0.2
    else:
        assert runs.warmup_strain(quick, scene) == quick.warmup_strain == 0.5


def test_without_chaining_every_run_starts_fresh():
    fresh = scale(chain_init=False)
    scene = Scene(1.02, 0.652, 1e-4, N=256)
    assert runs.chain_parent(fresh, scene) is None
    assert runs.chain_of(fresh, scene) == [scene]
    assert runs.warmup_strain(fresh, scene) == 0.5
    assert len(runs.chain_of(scale(), scene)) == 7


# ---- replicas


def test_replicas_have_their_own_seed_and_their_own_chain():
    replicated = scale(replicas={"ladder": 3, "wz": 2})
    fig8 = runs.figure_scenes(replicated, "fig8", quick_phi_J)
    assert len(fig8) == 3 * 2 * 7 and {s.replica for s in fig8} == {0, 1, 2}
    sweeps = runs.figure_scenes(replicated, "fig2", quick_phi_J)
    assert {s.replica for s in sweeps} == {0}
    large = [s for s in runs.figure_scenes(replicated, "fig11", quick_phi_J) if s.N == 512]
    assert {s.replica for s in large} == {0, 1}
    second = Scene(1.02, 0.652, 1e-4, N=256, replica=2)
    assert runs.chain_parent(replicated, second) == Scene(1.02, 0.652, 2e-4, N=256, replica=2)
    assert {s.replica for s in runs.chain_of(replicated, second)} == {2}
    assert [runs.seed_of(replicated, Scene(1.02, 0.652, 1e-4, N=256, replica=k))
            for k in range(3)] == [1, 2, 3]
    every = runs.all_scenes(replicated, quick_phi_J)
    assert runs.with_chains(replicated, every) == every


def test_one_replica_is_the_plan_without_replicas():
    plain, one = scale(), scale(replicas={"ladder": 1, "wz": 1, "sweeps": 1, "scans": 1})
    assert runs.all_scenes(plain, quick_phi_J) == runs.all_scenes(one, quick_phi_J)
    assert {s.replica for s in runs.all_scenes(plain, quick_phi_J)} == {0}


# ---- strains


#: The study's own fig 11c at the paper scale (docs/replicas.md): N = 65536
#: runs whose production an accuracy target decides.
STUDY_LARGE_N = {"N_large": 65536, "replicas": {"ladder": 4, "sweeps": 4, "scans": 4, "wz": 1},
                 "accuracy": {"check_every": 0.1, "production": {"N_large": {
                     "targets": {"wz_over_gammadot": 0.006}, "min_strain": 0.25,
                     "max_strain": 1.0}}}}


def test_fixed_strains_and_strains_decided_by_accuracy():
    quick, paper = scale(), scale("paper", **STUDY_LARGE_N)
    never = lambda *a: pytest.fail("no accuracy targets at this scale")  # noqa: E731
    scene = Scene(1.02, 0.652, 1e-4, N=256)
    assert strains.planned_strains(quick, scene, never) == (0.2, 1.0, False)
    assert strains.longest_strains(quick, scene, never) == (0.2, 1.0)
    calls = []

    def expected(spec, scene, check_every):
        calls.append((spec["targets"], scene.N, check_every))
        return 0.6

    large = Scene(1.5, 0.67, 1e-6, N=65536)
    assert runs.run_class(paper, large) == "N_large"
    assert strains.planned_strains(paper, large, expected) == (0.5, 0.6, True)
    assert strains.longest_strains(paper, large, expected) == (0.5, 1.0)
    assert calls[0] == ({"wz_over_gammadot": 0.006}, 65536, 0.1)
    standard = Scene(1.5, 0.67, 1e-6, N=1024)
    assert runs.run_class(paper, standard) == "N"
    # each of the 4 replicas of a scene produces a quarter (ensemble_production)
    assert strains.planned_strains(paper, standard, never) == (0.5, 0.25, False)
    auto = scale("quick", accuracy={"warmup": {"min_strain": 0.05, "max_strain": 0.5,
                                               "max_strain_chained": 0.3,
                                               "observables": ["p"]}})
    assert strains.planned_strains(auto, scene, never) == (0.3, 1.0, True)
    assert strains.planned_strains(auto, scene.at_rate(1e-2), never) == (0.5, 1.0, True)


def test_an_ensemble_produces_what_one_run_would():
    """With ensemble_production each of K replicas produces 1/K of the
    strain and keeps its whole warm-up; without it every run produces the
    scale's production strain (today's plan)."""
    plain = scale(replicas={"ladder": 4, "sweeps": 4, "scans": 4, "wz": 2})
    ensemble = scale(replicas={"ladder": 4, "sweeps": 4, "scans": 4, "wz": 2},
                     ensemble_production=True)
    ladder = Scene(1.02, 0.652, 1e-4, N=256, replica=3)
    large = Scene(1.02, 0.652, 1e-4, N=512, replica=1)
    assert runs.production_strain(plain, ladder) == plain.production_strain == 1.0
    assert runs.replica_count(ensemble, ladder) == 4
    assert runs.production_strain(ensemble, ladder) == 0.25
    assert runs.replica_count(ensemble, large) == 2
    assert runs.production_strain(ensemble, large) == 0.5
    warmup, strain, by_accuracy = strains.planned_strains(ensemble, ladder, None)
    assert (warmup, strain, by_accuracy) == (runs.warmup_strain(ensemble, ladder), 0.25, False)
    assert plain.problems() == [] and ensemble.problems() == []


def test_an_ensemble_needs_one_count_for_the_roles_that_share_runs():
    """A sweep density or a scan density may be phi_J, so the ladder, the
    sweeps and the scans share runs: their production share must agree."""
    uneven = scale(replicas={"ladder": 4}, ensemble_production=True)
    (problem,) = uneven.problems()
    assert "ladder (4), sweeps (1), scans (1) must be equal" in problem
    assert scale(replicas={"ladder": 4}).problems() == []        # whole runs: no conflict


def test_the_fewest_replicas_that_meet_a_wall_time_target():
    """Each replica adds its warm-up (w = 0.5) and produces 1/K of s = 1:
    CPU ~ K w + s, critical path ~ w + s / K (model of least_replicas)."""
    def evaluate(count):
        return count * 0.5 + 1.0, 0.5 + 1.0 / count

    chosen, tried = schedule.least_replicas(evaluate, 0.8)
    assert chosen == 4 and [t[0] for t in tried] == [1, 2, 4]
    assert tried[-1] == (4, 3.0, 0.75)
    assert schedule.least_replicas(evaluate, 1.5)[0] == 1
    none, tried = schedule.least_replicas(evaluate, 0.5)       # the warm-up's floor
    assert none is None and [t[0] for t in tried] == list(schedule.REPLICA_CANDIDATES)


# ---- the critical path


def test_the_critical_path_of_a_chain_a_fork_and_a_join():
    wall = {"a": 1.0, "b": 2.0, "c": 5.0, "d": 1.0, "e": 0.5}
    before = {"a": [], "b": ["a"], "c": ["a"], "d": ["b", "c"], "e": []}
    path = schedule.critical_path(list(wall), before.__getitem__, wall.__getitem__)
    assert path.seconds == 7.0 and path.runs == ("a", "c", "d")
    finish = schedule.finish_times(["d"], before.__getitem__, wall.__getitem__)
    assert {k: v[0] for k, v in finish.items()} == {"a": 1.0, "b": 3.0, "c": 6.0, "d": 7.0}
    assert schedule.critical_path([], before.__getitem__, wall.__getitem__).seconds == 0.0
    with pytest.raises(ValueError, match="cycle"):
        schedule.critical_path(["x"], {"x": ["y"], "y": ["x"]}.__getitem__, lambda n: 1.0)


def test_a_long_chain_needs_no_deep_recursion():
    n = 5000
    path = schedule.critical_path([n - 1], lambda k: [k - 1] if k else [], lambda k: 1.0)
    assert path.seconds == n and path.runs[0] == 0 and len(path.runs) == n


def test_the_make_span_bounds():
    # 100 s of work on 4 cores, critical path 10 s: at least 25 s, a greedy
    # schedule at most 35 s; a long chain dominates a wide cluster.
    assert schedule.makespan_bounds(100.0, 10.0, 4) == (25.0, 35.0)
    assert schedule.makespan_bounds(100.0, 60.0, 1000) == (60.0, 60.1)
    with pytest.raises(ValueError, match="at least one core"):
        schedule.makespan_bounds(1.0, 1.0, 0)


def test_the_quick_scales_critical_path_is_its_longest_chain():
    """Chains only (phi_J known): the longest chain is the large-N ladder of
    the slowest aspect ratio, top rate to bottom."""
    quick = scale()
    every = runs.all_scenes(quick, quick_phi_J)
    cost = {s: s.N / s.gammadot for s in every}
    path = schedule.critical_path(
        every, lambda s: [p for p in [runs.chain_parent(quick, s)] if p], cost.__getitem__)
    assert [s.gammadot for s in path.runs] == sorted(quick.rates, reverse=True)
    assert {s.N for s in path.runs} == {512}
    assert path.seconds == pytest.approx(sum(512 / g for g in quick.rates))


def test_long_runs_ask_for_the_threads_that_pay():
    speedups = {2: 1.45, 3: None, 4: 1.3}.get
    assert schedule.threads_for(10.0, speedups, most=4, from_seconds=100.0) == 1   # short
    assert schedule.threads_for(1e3, speedups, most=4, from_seconds=100.0) == 2    # best
    assert schedule.threads_for(1e3, speedups, most=1, from_seconds=100.0) == 1
    assert schedule.threads_for(1e3, {2: 0.76}.get, most=2, from_seconds=0.0) == 1  # no gain
    assert schedule.threads_for(1e3, speedups, most=4) == 1                         # no policy
    assert scale().most_threads == 1
    paper = scale("paper", threads={"most": 2, "from_hours": 24})
    assert (paper.most_threads, paper.threads_from_hours) == (2, 24.0)


# ---- the error check (docs/errors.md)


def test_the_error_check_runs_each_scene_as_its_replicas_each_in_its_own_chain():
    quick = scale()
    found = runs.error_check_scenes(quick)
    block = CONFIG["scales"]["quick"]["error_check"]
    assert len(found) == len(block["scenes"]) * block["replicas"]
    assert {s.replica for s in found} == set(range(block["replicas"]))
    assert all(s.N == quick.N and math.isinf(s.mu) for s in found)
    # replica 0 of a scene the figures run is that very run
    assert Scene(1.02, 0.652, 1e-3, INF, 256) in found
    assert Scene(1.02, 0.652, 1e-3, INF, 256) in runs.all_scenes(quick, quick_phi_J)
    # at 1e-3 replica k starts from replica k at the next higher rate
    lower = Scene(1.02, 0.54, 1e-3, INF, 256, replica=5)
    assert runs.chain_parent(quick, lower) == Scene(1.02, 0.54, 1e-2, INF, 256, replica=5)
    assert runs.seed_of(quick, lower) == quick.seed + 5


def test_a_scale_without_an_error_check_is_refused_in_one_line():
    with pytest.raises(ValueError, match="scale paper has no error_check block"):
        runs.error_check_scenes(scale("paper"))


def test_the_paper_scale_draws_fig_11c_from_replicas_of_N():
    """As configured: fig 11c's scenes at N = 1024 as 23 replicas, the other
    figures' as 4; every replica produces a quarter of the strain (fig 11c's
    23 x 0.25 = 5.75 in all); the extra replicas chain in their own line;
    the phi_J scans stop at 1e-6."""
    paper = scale("paper")
    phi_J = lambda alpha: paper.configured_phi_J(alpha) or 0.675  # noqa: E731
    fig11 = runs.figure_scenes(paper, "fig11", phi_J)
    fig5 = runs.figure_scenes(paper, "fig5", phi_J)
    assert {s.N for s in fig11} == {1024}
    at = lambda scenes, a, g: sorted({s.replica for s in scenes  # noqa: E731
                                      if s.alpha == a and s.gammadot == g})
    assert at(fig11, 2.5, 1e-8) == list(range(23)) and at(fig5, 2.5, 1e-8) == list(range(4))
    assert at(fig11, 1.05, 1e-8) == list(range(4))   # not one of alphas_wz
    extra = Scene(2.5, 0.675, 1e-8, N=1024, replica=9)
    assert runs.production_strain(paper, extra) == 0.25
    assert runs.chain_parent(paper, extra) == extra.at_rate(2e-8)
    assert min(paper.scan_rates) == 1e-6 and min(paper.rates) == 1e-8
