"""The scales' DAGs (dry runs): the rate ladders, sweeps and scans each run
belongs to, which run starts from which (chain_init), the warm-ups, and the
workstation scale's cost before running."""
import re
import shlex

import pytest

from test_pipeline import REPO, snakemake

#: Every test here starts Snakemake: the slow tier (docs/testing.md).
pytestmark = pytest.mark.slow

def engine_runs(stdout):
    """The options of every `engine run` command of a dry run (-p)."""
    runs = {}
    for line in stdout.splitlines():
        if " -m engine run " not in line:
            continue
        words = shlex.split(line.split(" -m engine run ", 1)[1].split(" > ")[0])
        options, k = {}, 0
        while k < len(words):
            flag = k + 1 == len(words) or words[k + 1].startswith("--")
            options[words[k]] = True if flag else words[k + 1]
            k += 1 if flag else 2
        runs[options["--out"]] = options
    return runs


@pytest.fixture(scope="module")
def quick_dry_run(tmp_path_factory):
    out = snakemake("-n", "-p", "--cores", "2", "--config", "scale=quick",
                    cwd=tmp_path_factory.mktemp("quick"))
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    return out.stdout


@pytest.fixture(scope="module")
def quick_runs(quick_dry_run):
    return engine_runs(quick_dry_run)


def path(alpha, phi, gammadot, N=256, mu="inf"):
    return (f"results/quick/runs/alpha~{alpha}/phi~{phi}/gammadot~{gammadot}/mu~{mu}/"
            f"N~{N}.nc")


def test_quick_ladder_at_phi_J_chains_through_every_rate(quick_runs):
    """At phi_J(1.02) every rate of the 1-2-5 ladder from 1e-2 down to the
    study's top rate 1e-4 runs, each from the next higher one, with the
    short chained warm-up; the top rate starts fresh with the long one."""
    ladder = ["1e-02", "5e-03", "2e-03", "1e-03", "5e-04", "2e-04", "1e-04"]
    for higher, lower in zip(ladder, ladder[1:]):
        run = quick_runs[path("1.02", "0.652", lower)]
        assert run["--init-from"] == path("1.02", "0.652", higher)
        assert float(run["--warmup-strain"]) == 0.2
    top = quick_runs[path("1.02", "0.652", "1e-02")]
    assert "--init-from" not in top and float(top["--warmup-strain"]) == 0.5


def test_quick_sweeps_run_one_rate_a_decade(quick_runs):
    """A density sweep (here alpha 1.02 at phi 0.60, with and without the
    cap) runs 1e-2, 1e-3 and 1e-4 only, 1e-4 starting from 1e-3."""
    for mu in ("inf", "0.1"):
        rates = sorted(p.split("gammadot~")[1].split("/")[0] for p in quick_runs
                       if f"alpha~1.02/phi~0.600/" in p and f"mu~{mu}/" in p)
        assert rates == ["1e-02", "1e-03", "1e-04"], (mu, rates)
        assert quick_runs[path("1.02", "0.600", "1e-04", mu=mu)]["--init-from"] \
            == path("1.02", "0.600", "1e-03", mu=mu)


def test_quick_scans_use_the_top_of_the_ladder(quick_runs):
    """Before phi_J(1.5) is known, its scan runs only at the scan rates."""
    rates = {p.split("gammadot~")[1].split("/")[0] for p in quick_runs
             if "alpha~1.50/" in p}
    assert rates == {"1e-03", "2e-03", "5e-03", "1e-02"}


def test_quick_every_swept_figure_shows_the_study_top_rate(quick_dry_run):
    """Each figure drawn against phi or gammadot reads runs at 1e-4 (the
    runs each figure's dataset aggregates, from its `analysis aggregate`
    command; figs 5, 6 and 11 also read runs at a phi_J yet to be determined)."""
    reads = {}
    for line in quick_dry_run.splitlines():
        match = re.search(r"-m analysis aggregate results/quick/datasets/(fig\d+)-runs.nc"
                          r" (.*?) >", line)
        if match:
            reads[match.group(1)] = match.group(2).split()
    for figure in ("fig2", "fig3", "fig4", "fig7", "fig8", "fig9", "fig10"):
        assert any("gammadot~1e-04" in run for run in reads[figure]), figure


@pytest.mark.slow
def test_workstation_dag_and_estimate(tmp_path):
    """The workstation scale builds its DAG, and `estimate` puts it within an
    overnight run on 32 cores: at most 300 CPU hours, no run over 6 hours."""
    dry = snakemake("-n", "--cores", "32", "--config", "scale=workstation", cwd=tmp_path)
    assert dry.returncode == 0, dry.stdout[-3000:] + dry.stderr[-3000:]
    out = snakemake("--cores", "1", "estimate", "--config", "scale=workstation",
                    cwd=tmp_path)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    total = next(line.split() for line in out.stdout.splitlines()
                 if line.startswith("total"))
    assert float(total[3]) <= 300 and float(total[4]) <= 6, out.stdout[-2000:]


@pytest.mark.parametrize("key, value, message", [
    ("scan_gammadots", "[1.0e-4, 2.0e-4, 5.0e-4, 1.0e-3]", "highest"),
    ("sweep_gammadots", "[3.0e-4, 1.0e-2]", "not one of gammadots"),
])
@pytest.mark.slow
def test_rate_subsets_are_checked(tmp_path, key, value, message):
    text = (REPO / "config.yaml").read_text()
    start = text.index("  quick:")
    line = re.compile(rf"^    {key}: .*$", re.M)
    match = line.search(text, start)
    config = tmp_path / "bad.yaml"
    config.write_text(text[:match.start()] + f"    {key}: {value}" + text[match.end():])
    out = snakemake("-n", "--cores", "1", "--configfile", str(config), cwd=tmp_path)
    assert out.returncode != 0
    errors = [l for l in out.stderr.splitlines() if l.startswith("error: config:")]
    assert len(errors) == 1 and key in errors[0] and message in errors[0], out.stderr[-2000:]


def _cost_runs(runs):
    """The cost study's runs of a dry run, by the path without its seed: the
    seeds each setting runs with (checked against the --seed it is given)."""
    settings = {}
    for out, options in runs.items():
        if "/cost/runs/" not in out:
            continue
        stem, seed = out.rsplit("/seed~", 1)
        assert seed == f"{options['--seed']}.nc", out
        settings.setdefault(stem, []).append(int(options["--seed"]))
    return settings


def test_quick_cost_study_runs_replicas(quick_runs):
    """cost.replicas = 4 at the quick scale: every systematic setting and the
    reference run with seeds 1 to 4, the strain series once (seed 1): 10 time
    steps, 4 tolerances, 2 other N and the reference, 4 times each, plus 4
    strains, 72 runs."""
    settings = _cost_runs(quick_runs)
    strain = {stem: seeds for stem, seeds in settings.items() if "/strain~8/" not in stem}
    assert len(strain) == 4 and all(seeds == [1] for seeds in strain.values())
    replicated = {stem: sorted(seeds) for stem, seeds in settings.items()
                  if stem not in strain}
    assert len(replicated) == 10 + 4 + 2 + 1
    assert all(seeds == [1, 2, 3, 4] for seeds in replicated.values()), replicated
    assert sum(len(seeds) for seeds in settings.values()) == 72


def test_smoke_cost_study_runs_once(tmp_path):
    """cost.replicas left at its default 1 (smoke): one run per setting at the
    scale's seed, 17 runs (19 points and the reference, 3 of them the
    reference itself)."""
    out = snakemake("cost", "-n", "-p", "--cores", "2", "--config", "scale=smoke",
                    cwd=tmp_path)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    settings = _cost_runs(engine_runs(out.stdout))
    assert len(settings) == 17 and all(seeds == [1] for seeds in settings.values())
