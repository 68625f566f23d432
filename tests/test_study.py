"""Study files and the generated graph-set families (lmicons.studies.study,
lmicons.model.families)."""

from __future__ import annotations

import hashlib
import io
import json
import re
from fractions import Fraction

import networkx as nx
import numpy as np
import pytest
from conftest import has_spanning_tree_oracle
from hypothesis import given
from hypothesis import strategies as st

import lmicons
from lmicons import ArgumentError, GraphSet, StudyError, load_study, random_graph_set
from lmicons.cli.commands import main
from lmicons.studies.study import TASKS, row_id

FAMILIES = ("random-directed", "random-undirected", "relabelled-copies")


# ---------------------------------------------------------------------------- an oracle
def documented_stream_graph(family, n, p, weights, seed, s, directed):
    """The first draw of graph stream ``s`` with a spanning tree, re-implemented from the
    specification in the lmicons.model.families docstring (hashlib and Fractions only)."""
    key = json.dumps(["lmicons-graph/1", family, n, _fs(p), [_fs(w) for w in weights], seed,
                      s], separators=(",", ":")).encode()
    words = []
    for k in range(10**6):
        d = hashlib.sha256(key + k.to_bytes(8, "big")).digest()
        words.extend(int.from_bytes(d[i:i + 8], "big") for i in range(0, 32, 8))
        if len(words) > 50000:
            break
    it = iter(words)

    def below(k):
        while True:
            w = next(it)
            if w < 2**64 - 2**64 % k:
                return w % k

    while True:
        A = [[Fraction(0)] * n for _ in range(n)]
        for i in range(n):
            for j in range(n) if directed else range(i + 1, n):
                if i != j and next(it) < p * 2**64:
                    A[i][j] = weights[below(len(weights))]
                    if not directed:
                        A[j][i] = A[i][j]
        if has_spanning_tree_oracle(A):
            return A, below


def _fs(x):
    x = Fraction(x)
    return str(x.numerator) if x.denominator == 1 else f"{x.numerator}/{x.denominator}"


# ---------------------------------------------------------------------------- families
@pytest.mark.parametrize("family", ["random-directed", "random-undirected"])
def test_random_graph_set_follows_the_documented_stream(family):
    """Every graph is exactly the one the documented SHA-256 stream gives (so the sets are
    the same on every machine and library version)."""
    ws = [Fraction(1), Fraction(5, 2)]
    gs = random_graph_set(family, 5, 3, p="0.4", weights=["1", "5/2"], seed=11)
    for s in range(1, 4):
        A, _ = documented_stream_graph(family, 5, Fraction(2, 5), ws, 11, s,
                                       family == "random-directed")
        assert [list(r) for r in gs.adjacency[s - 1]] == A


def test_relabelled_copies_follow_the_documented_stream():
    """Copy s + 1 is the base graph relabelled by the Fisher-Yates permutation of stream s."""
    gs = random_graph_set("relabelled-copies", 6, 3, p=0.3, seed=2)
    base, _ = documented_stream_graph("relabelled-copies", 6, Fraction(3, 10), [Fraction(1)],
                                      2, 0, True)
    assert [list(r) for r in gs.adjacency[0]] == base
    for s in (1, 2):
        key = json.dumps(["lmicons-graph/1", "relabelled-copies", 6, "3/10", ["1"], 2, s],
                         separators=(",", ":")).encode()
        words = []
        for k in range(4):
            d = hashlib.sha256(key + k.to_bytes(8, "big")).digest()
            words.extend(int.from_bytes(d[i:i + 8], "big") for i in range(0, 32, 8))
        it = iter(words)
        perm = list(range(6))
        for i in range(5, 0, -1):
            while True:
                w = next(it)
                if w < 2**64 - 2**64 % (i + 1):
                    break
            j = w % (i + 1)
            perm[i], perm[j] = perm[j], perm[i]
        copy = [[base[perm[i]][perm[j]] for j in range(6)] for i in range(6)]
        assert [list(r) for r in gs.adjacency[s]] == copy


@given(family=st.sampled_from(FAMILIES), n=st.integers(2, 7), m=st.integers(1, 3),
       p=st.sampled_from(["0.2", "0.5", "1"]), seed=st.integers(0, 10**6),
       weights=st.lists(st.sampled_from(["1", "2", "1/3", "0.7"]), min_size=1, max_size=3))
def test_random_graph_sets_are_reproducible_and_have_spanning_trees(family, n, m, p, seed,
                                                                    weights):
    """Property: the same arguments give the same set; every graph has a directed spanning
    tree (connected, undirected) by an independent networkx check; weights are exactly the
    given values; relabelled copies are isomorphic to the first graph."""
    gs = random_graph_set(family, n, m, p=p, weights=weights, seed=seed)
    assert gs == random_graph_set(family, n, m, p=p, weights=weights, seed=seed)
    assert (gs.n, gs.m) == (n, m)
    allowed = {Fraction(0)} | {Fraction(w) for w in weights}
    for A in gs.adjacency:
        assert has_spanning_tree_oracle(A)
        assert {w for row in A for w in row} <= allowed
        if family == "random-undirected":
            assert nx.is_connected(nx.from_numpy_array(np.array(A, dtype=float)))
            assert all(A[i][j] == A[j][i] for i in range(n) for j in range(n))
    if family == "relabelled-copies":  # every copy is isomorphic to G1 (weights included)
        g = [nx.from_numpy_array(np.array(A, dtype=float), create_using=nx.DiGraph)
             for A in gs.adjacency]
        same = lambda a, b: a["weight"] == b["weight"]  # noqa: E731
        assert all(nx.is_isomorphic(g[0], h, edge_match=same) for h in g[1:])
    if m > 1:  # the key has no m: the set with m - 1 graphs is a prefix
        fewer = random_graph_set(family, n, m - 1, p=p, weights=weights, seed=seed)
        assert fewer.adjacency == gs.adjacency[:m - 1]


def test_random_graph_sets_draw_edges_with_probability_p():
    """Over 40 seeds the fraction of present edges is p (n = 12, where almost every draw has
    a spanning tree, so the redraws hardly bias it): binomial 4-sigma bounds."""
    n, p, seeds = 12, 0.3, 40
    edges = sum(1 for s in range(seeds) for A in random_graph_set(
        "random-directed", n, 1, p=p, seed=s).adjacency for row in A for w in row if w)
    trials = seeds * n * (n - 1)
    assert abs(edges / trials - p) < 4 * (p * (1 - p) / trials) ** 0.5
    seeds_differ = {random_graph_set("random-directed", n, 1, p=p, seed=s).adjacency
                    for s in range(10)}
    assert len(seeds_differ) == 10


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"family": "random", "n": 3, "m": 1, "p": 0.5}, "family must be one of"),
    ({"family": "random-directed", "n": 1, "m": 1, "p": 0.5}, "n must be an integer >= 2"),
    ({"family": "random-directed", "n": 3, "m": 0, "p": 0.5}, "m must be an integer >= 1"),
    ({"family": "random-directed", "n": 3, "m": 1, "p": 0}, "p must be in (0, 1]"),
    ({"family": "random-directed", "n": 3, "m": 1, "p": 0.5, "weights": [0]},
     "weights must be > 0"),
    ({"family": "random-directed", "n": 3, "m": 1, "p": 0.5, "seed": -1},
     "seed must be an integer >= 0"),
    ({"family": "random-undirected", "n": 12, "m": 1, "p": "1/1000"},
     "no connected graph in 1000 draws"),
])
def test_random_graph_set_rejects_bad_arguments(kwargs, message):
    with pytest.raises(ArgumentError, match=re.escape(message)):
        random_graph_set(kwargs.pop("family"), kwargs.pop("n"), kwargs.pop("m"), **kwargs)


# ---------------------------------------------------------------------------- study files
STUDY = """\
name: demo
task: certify
h: 0.45
options: {use_sdp: false}
graphs:
  family: random-directed
  n: [3, 4]
  m: 2
  p: 0.3
  weights: [1, 0.5]
  seeds: 3
"""


def test_yaml_and_json_studies_give_the_same_exact_rows(tmp_path):
    """YAML and JSON of one study load to the same rows and ids; numbers are exact (h = 9/20,
    p = 3/10, weight 1/2) and each row is random_graph_set of its own parameters."""
    y = tmp_path / "demo.yaml"
    y.write_text(STUDY)
    j = tmp_path / "demo.json"
    j.write_text(json.dumps({"name": "demo", "task": "certify", "h": 0.45,
                             "options": {"use_sdp": False},
                             "graphs": {"family": "random-directed", "n": [3, 4], "m": 2,
                                        "p": 0.3, "weights": [1, 0.5], "seeds": 3}}))
    a, b = load_study(y), load_study(j)
    assert a.h == Fraction(9, 20) and a.options == {"use_sdp": False}
    assert [r.id for r in a.rows] == [r.id for r in b.rows]
    assert len({r.id for r in a.rows}) == len(a.rows) == 6
    for r in a.rows:
        assert r.p == Fraction(3, 10) and r.weights == (Fraction(1), Fraction(1, 2))
        assert r.graph_set == random_graph_set("random-directed", r.n, r.m, p="3/10",
                                               weights=["1", "1/2"], seed=r.seed)
        assert r.id == row_id(r.graph_set.to_dict(), "certify", "9/20", {"use_sdp": False})
    assert [(r.n, r.seed) for r in a.rows] == [(3, 0), (3, 1), (3, 2), (4, 0), (4, 1), (4, 2)]


def test_row_ids_depend_on_graph_set_task_h_and_options(tmp_path):
    """Changing the options, h or the task changes every id; the same study keeps them."""
    base = {"task": "certify", "h": "1/2", "graphs": {"family": "random-undirected",
                                                      "n": 3, "m": 1, "p": 1}}
    ids = {r.id for r in lmicons.Study.from_dict(base).rows}
    assert ids == {r.id for r in lmicons.Study.from_dict(dict(base)).rows}
    for change in ({"h": "1/3"}, {"options": {"use_sdp": False}}, {"task": "rate"}):
        other = {r.id for r in lmicons.Study.from_dict({**base, **change}).rows}
        assert other.isdisjoint(ids)


def test_files_rows_load_each_graph_set_file(tmp_path):
    """graphs: {files: glob} gives one row per file (relative to the study file), sorted."""
    rec = tmp_path / "recorded"
    rec.mkdir()
    for name in ("path-3", "star-5", "paper-example-2"):
        (rec / f"{name}.json").write_text(json.dumps(GraphSet.example(name).to_dict()))
    (tmp_path / "s.yaml").write_text("task: max-h\ngraphs: {files: 'recorded/*.json'}\n")
    s = load_study(tmp_path / "s.yaml")
    assert [r.graph_set.name for r in s.rows] == ["paper-example-2", "path-3", "star-5"]
    assert [r.family for r in s.rows] == ["files"] * 3
    for r in s.rows:
        assert r.graph_set == GraphSet.example(r.graph_set.name)
        assert r.source.endswith(f"{r.graph_set.name}.json") and r.seed is None


BAD = [
    ("task: [max-h\n", "not valid YAML"),
    ("task: max-h\ngraph: {files: x}\n", "graph: unknown key (keys: name, description"),
    ("graphs: {files: x}\n", "task: missing"),
    ("task: maxh\ngraphs: {files: x}\n", "task: 'maxh' is not one of max-h, certify, rate"),
    ("task: [max-h]\ngraphs: {files: x}\n", "task: ['max-h'] is not one of max-h, certify"),
    ("task: certify\ngraphs: {files: x}\n", "h: missing (task certify runs at one h)"),
    ("task: max-h\nh: 0.5\ngraphs: {files: x}\n", "h: 0.5 is not used by task max-h"),
    ("task: rate\nh: -0.5\ngraphs: {files: x}\n", "h: -0.5 is not > 0"),
    ("task: rate\nh: fast\ngraphs: {files: x}\n", "h: 'fast' is not a finite number"),
    ("task: max-h\noptions: {rtl: 1.0e-4}\ngraphs: {files: x}\n",
     "options.rtl: unknown option of max_certified_h (options: rtol, max_solves, falsify"),
    ("task: max-h\noptions: {progress: 1}\ngraphs: {files: x}\n",
     "options.progress: not an option (set by the runner)"),
    ("task: max-h\noptions: {max_solves: many}\ngraphs: {files: x}\n",
     "options.max_solves: 'many' is not an integer"),
    ("task: max-h\noptions: {falsify: 1}\ngraphs: {files: x}\n",
     "options.falsify: 1 is not true or false"),
    ("task: max-h\noptions: {rtol: 2}\ngraphs: {files: x}\n",
     "options: rtol must be in [1e-12, 0.5], got 2"),
    ("task: certify\nh: 0.5\noptions: {kappa: 1.5}\ngraphs: {files: x}\n",
     "options: kappa must be in (0, 1], got 1.5"),
    ("task: certify\nh: 0.5\noptions: {rho_c: 0.12345678901234567890}\ngraphs: {files: x}\n",
     "options.rho_c: 0.12345678901234567890 has more digits than a float holds"),
    ("task: max-h\ngraphs: [1, 2]\n", "graphs: [1, 2] is not a mapping"),
    ("task: max-h\ngraphs: {family: random, n: 3, m: 1, p: 0.5}\n",
     "graphs.family: 'random' is not one of random-directed"),
    ("task: max-h\ngraphs: {family: random-directed, n: 1, m: 1, p: 0.5}\n",
     "graphs.n: 1 is not an integer >= 2"),
    ("task: max-h\ngraphs: {family: random-directed, n: [3, 3], m: 1, p: 0.5}\n",
     "graphs.n: [3, 3] repeats a value"),
    ("task: max-h\ngraphs: {family: random-directed, n: 3, p: 0.5}\n", "graphs.m: missing"),
    ("task: max-h\ngraphs: {family: random-directed, n: 3, m: 2.5, p: 0.5}\n",
     "graphs.m: 2.5 is not an integer >= 1"),
    ("task: max-h\ngraphs: {family: random-directed, n: 3, m: 1, p: 1.5}\n",
     "graphs.p: 1.5 is not in (0, 1]"),
    ("task: max-h\ngraphs: {family: random-directed, n: 3, m: 1, p: 0.5, weights: [1, 0]}\n",
     "graphs.weights: 0 is not > 0"),
    ("task: max-h\ngraphs: {family: random-directed, n: 3, m: 1, p: 0.5, seeds: 0}\n",
     "graphs.seeds: 0 is not an integer >= 1"),
    ("task: max-h\ngraphs: {family: random-directed, n: 3, m: 1, p: 0.5, size: 3}\n",
     "graphs.size: unknown key"),
    ("task: max-h\ngraphs: {family: random-undirected, n: 12, m: 1, p: 0.0001}\n",
     "graphs.p: random-undirected: no connected graph in 1000 draws"),
    ("task: max-h\ngraphs: {files: 'nothing/*.json'}\n",
     "graphs.files: 'nothing/*.json' matches no file"),
    ("task: max-h\ngraphs: {files: 'g/*.json', n: 3}\n", "graphs.n: not allowed with graphs.files"),
    ("task: max-h\ngraphs: {files: 'bad/*.json'}\n", "bad.json: graph 'G1': entry (1, 2)"),
    ("task: max-h\ngraphs: {files: 'dup/*.json'}\n", "are the same graph set"),
]


@pytest.fixture
def study_dir(tmp_path):
    (tmp_path / "g").mkdir()
    (tmp_path / "g" / "a.json").write_text(json.dumps(GraphSet.example("path-3").to_dict()))
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "bad.json").write_text('{"graphs": {"G1": {"adjacency": '
                                               '[[0, -1], [1, 0]]}}}')
    (tmp_path / "dup").mkdir()
    for f in ("x.json", "y.json"):
        (tmp_path / "dup" / f).write_text(json.dumps(GraphSet.example("path-3").to_dict()))
    return tmp_path


@pytest.mark.parametrize(("text", "message"), BAD)
def test_bad_study_files_give_one_line_errors_naming_file_key_and_value(study_dir, text,
                                                                       message):
    """Each bad study is a StudyError whose one-line message starts with the file and
    names the key and the value; the CLI prints it on one line and exits 2."""
    path = study_dir / "study.yaml"
    path.write_text(text)
    with pytest.raises(StudyError) as info:
        load_study(path)
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith(str(path)), msg
    assert message in msg, msg
    out, err = io.StringIO(), io.StringIO()
    code = main(["sweep", str(path), "--out", str(study_dir / "out")], stdout=out, stderr=err)
    assert code == 2 and err.getvalue().count("\n") == 1 and message in err.getvalue()
    assert out.getvalue() == "" and not (study_dir / "out").exists()


def test_options_are_checked_against_the_current_signature(monkeypatch):
    """An option the API function gains later (here a wrapper with ``smoothing: int``) is
    accepted and passed through; its annotated type and unknown names are still checked."""
    real = TASKS["max-h"]

    def max_certified_h(gs, *, smoothing: int = 1, rtol: float = 1e-6):
        assert smoothing >= 1
        return real(gs, rtol=rtol)

    monkeypatch.setitem(TASKS, "max-h", max_certified_h)
    base = {"task": "max-h", "graphs": {"family": "random-directed", "n": 3, "m": 1, "p": 1}}
    s = lmicons.Study.from_dict({**base, "options": {"smoothing": 2, "rtol": 1e-3}})
    assert s.options == {"smoothing": 2, "rtol": 1e-3}
    with pytest.raises(StudyError, match="options.smoothing: 'two' is not an integer"):
        lmicons.Study.from_dict({**base, "options": {"smoothing": "two"}})
    monkeypatch.setitem(TASKS, "max-h", real)
    with pytest.raises(StudyError, match="options.smoothing: unknown option of max_certified_h"):
        lmicons.Study.from_dict({**base, "options": {"smoothing": 2}})
    # the options max_certified_h has today pass through, checked by its own argument checks
    s = lmicons.Study.from_dict({**base, "options": {"degree": 4}})
    assert s.options["degree"] == 4
    with pytest.raises(StudyError, match="options: .*degree"):
        lmicons.Study.from_dict({**base, "options": {"degree": 5}})
    with pytest.raises(StudyError, match="options: sector= .*degree must be 2"):
        lmicons.Study.from_dict({**base, "options": {"degree": 4, "sector": "1/2,1"}})
