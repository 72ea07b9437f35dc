"""The benchmark listing's upper-bound cache: computed once per file, read after,
computed again when the file changes or the cache holds anything but numbers."""

import json
import math

import pytest

from pso_decpomdp.benchmarks import bound_cache, catalog, instances
from pso_decpomdp.dpomdp.bounds import upper_bound
from pso_decpomdp.dpomdp.parser import load_dpomdp


@pytest.fixture
def cache_dir(tmp_path, monkeypatch):
    monkeypatch.setenv("DECPOMDP_PSO_CACHE_DIR", str(tmp_path / "cache"))
    return tmp_path / "cache"


@pytest.fixture
def files(tmp_path):
    paths = {}
    for name in ("a", "b"):
        paths[name] = tmp_path / f"{name}.dpomdp"
        paths[name].write_text(f"model {name}\n")
    return paths


def _counting(values):
    calls = []

    def compute(path):
        calls.append(path.stem)
        return values[path.stem]
    return compute, calls


def test_a_bound_is_computed_once_then_read(cache_dir, files):
    compute, calls = _counting({"a": 1.5, "b": -2.0})
    assert bound_cache.cached_bounds(files, 0.9, compute) == {"a": 1.5, "b": -2.0}
    assert bound_cache.cached_bounds(files, 0.9, compute) == {"a": 1.5, "b": -2.0}
    assert calls == ["a", "b"]
    assert (cache_dir / "upper_bounds.json").is_file()


def test_an_edited_file_or_another_discount_is_computed_again(cache_dir, files):
    compute, calls = _counting({"a": 1.5, "b": -2.0})
    bound_cache.cached_bounds(files, 0.9, compute)
    files["a"].write_text("model a, edited\n")
    bound_cache.cached_bounds(files, 0.9, compute)
    bound_cache.cached_bounds(files, 0.95, compute)
    assert calls == ["a", "b", "a", "a", "b"]
    # only the entries of the last listing are kept
    assert len(json.loads((cache_dir / "upper_bounds.json").read_text())) == 2


@pytest.mark.parametrize("text", ["not json", "[1, 2]", "{KEY: \"1.5\"}",
                                  "{KEY: true}", "{KEY: NaN}"])
def test_a_cache_holding_anything_but_numbers_is_computed_again(cache_dir, files,
                                                                  text):
    key = bound_cache.bound_key(files["a"], 0.9)
    cache_dir.mkdir()
    (cache_dir / "upper_bounds.json").write_text(text.replace("KEY", json.dumps(key)))
    compute, calls = _counting({"a": 1.5})
    assert bound_cache.cached_bounds({"a": files["a"]}, 0.9, compute) == {"a": 1.5}
    assert calls == ["a"]


def test_a_cache_that_cannot_be_written_still_gives_the_bounds(tmp_path, monkeypatch,
                                                              files):
    blocker = tmp_path / "a file"
    blocker.write_text("")
    monkeypatch.setenv("DECPOMDP_PSO_CACHE_DIR", str(blocker / "cache"))
    compute, _ = _counting({"a": 1.5, "b": -2.0})
    assert bound_cache.cached_bounds(files, 0.9, compute) == {"a": 1.5, "b": -2.0}


def test_the_listed_bounds_equal_bounds_of_the_whole_models(cache_dir, monkeypatch):
    first = catalog.benchmark_table()  # computes and caches every bound
    monkeypatch.setattr(catalog, "inf_bound", lambda path: pytest.fail("recomputed"))
    again = catalog.benchmark_table()  # reads the cache only
    column = "upper bound (γ = 0.9, h = inf)"
    assert list(again[column]) == list(first[column])
    for name, value in zip(first["instance"], first[column], strict=True):
        model = load_dpomdp(instances()[name])
        assert value == round(upper_bound(model, math.inf, 0.9).value, 6), name
