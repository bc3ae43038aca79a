"""The serving process's preparation (app/warmup.py): once; then the collector is set for a server."""
import gc

from app.warmup import FULL_COLLECTION_AFTER, warm_up


def test_warm_up_runs_once_then_freezes_what_is_loaded_and_spaces_full_collections():
    before = gc.get_threshold()
    assert gc.get_freeze_count() == 0
    try:
        spent = warm_up()
        frozen = gc.get_freeze_count()
        assert spent > 0
        assert frozen > 10_000                       # the libraries, the kernels, this process's modules
        assert gc.get_threshold() == (before[0], before[1], FULL_COLLECTION_AFTER)
        assert warm_up() == 0.0                      # later calls: nothing done, nothing frozen again
        assert gc.get_freeze_count() == frozen
    finally:
        gc.unfreeze()
        gc.set_threshold(*before)
