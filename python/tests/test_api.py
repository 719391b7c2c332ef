"""help() documents the whole public API: every public class and function has a docstring, and
every public member of a class has its own or is described in its class's (the Episode arrays)."""
import inspect
import pydoc

import pytest

import dtmr
from dtmr import reach, trees


def public_objects():
    for module in (dtmr, reach, trees):
        for name in module.__all__:
            obj = getattr(module, name)
            if not (inspect.ismodule(obj) or isinstance(obj, str)):
                yield f"{module.__name__}.{name}", obj


def own_doc(member):
    doc = (member.__doc__ or "").strip()
    # pybind11 gives an undocumented method a docstring that is its signature alone.
    return doc and not (doc.startswith("(self") and "\n" not in doc)


@pytest.mark.parametrize("name, obj", list(public_objects()), ids=lambda v: str(v)[:40])
def test_every_public_name_is_documented(name, obj):
    assert (obj.__doc__ or "").strip(), f"{name} has no docstring"
    if inspect.isclass(obj):
        undocumented = [m for m, v in vars(obj).items() if not m.startswith("_")
                        and not own_doc(v) and m not in obj.__doc__]
        assert not undocumented, f"{name}: {undocumented} have no documentation"


def test_help_shows_arguments_and_what_is_returned():
    text = pydoc.render_doc(reach.reachable_set, renderer=pydoc.plaintext)
    for word in ("prediction", "sigma_a", "frame", "footprint", "pieces", "Releases the GIL"):
        assert word in text
    text = pydoc.render_doc(dtmr.simulate, renderer=pydoc.plaintext)
    assert "failure" in text and "seed" in text and "Episode" in text
    assert "separations" in pydoc.render_doc(reach.decide, renderer=pydoc.plaintext)


@pytest.mark.parametrize("call", [
    lambda s: dtmr.simulate(None),
    lambda s: dtmr.Plant(None),
    lambda s: dtmr.train(None),
    lambda s: dtmr.run(None, None),
    lambda s: dtmr.RecoveryLoop(s, None),
    lambda s: dtmr.audit(s, None),
    lambda s: reach.FreeSpace(None),
    lambda s: reach.motion_bounds(None, "wind"),
    lambda s: reach.decide(None, s),
    lambda s: reach.decide(reach.reachable_set([[0, 0], [1, 0]], [0, 0], [0, 0], 0.1), None),
    lambda s: trees.DecisionTree().fit(None, None),
], ids=["simulate", "Plant", "train", "run", "RecoveryLoop", "audit", "FreeSpace",
        "motion_bounds", "decide", "decide-map", "fit"])
def test_none_for_an_object_is_a_type_error_not_a_crash(tiny, call):
    with pytest.raises((TypeError, ValueError)):
        call(tiny)


def test_check_names_what_it_needs(tiny):
    with pytest.raises(TypeError, match="certificate must be a path or a dict, got NoneType"):
        dtmr.check(None)
    with pytest.raises(TypeError, match="trusted inputs must be a path or a dict, got int"):
        dtmr.check({}, trusted=3)
