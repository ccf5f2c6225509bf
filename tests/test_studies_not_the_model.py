"""frictionlib.studies.not_the_model: notebook 04's plants that are not the model."""

import math

import pytest

from frictionlib.params import Rig
from frictionlib.studies import not_the_model as nm

SMALL = {"model": Rig(), "delay 4 ms": nm.SEVERE["delay 4 ms"],
         "belt at 40 Hz": nm.SEVERE["belt at 40 Hz"]}


@pytest.fixture(scope="module")
def study():
    return nm.effects_study(SMALL, phases=(0.0,))


def test_every_effect_runs_every_controller_and_task(study):
    t = study.table
    assert len(t) == 3 * 3 * 2
    assert set(t.plant) == set(SMALL) and t.error.map(math.isfinite).all()


def test_the_claims_follow_their_stated_rules(study):
    c = nm.claims(study)
    assert set(c.effect) == {"delay 4 ms", "belt at 40 Hz"}
    for r in c.itertuples():
        if r.claim == "step":
            assert r.holds == (r.surviving > 0.5)
        else:
            assert r.holds == (r.error < r.pd_error)
    sentences = nm.claim_sentences(study)
    assert len(sentences) == 2 and all("against PD" in s for s in sentences)
    assert not any(word in " ".join(sentences) for word in ("nan", "inf"))


def test_the_error_traces_are_the_runs_errors(study):
    traces = nm.error_traces(study, "delay 4 ms", "1 cm step")
    run = study.traces[("1 cm step", "PD", "delay 4 ms")].data
    assert (traces["PD"].effect == run.x - run.x_d).all()


def test_an_effects_study_needs_the_model_and_known_names():
    with pytest.raises(ValueError, match="'model'"):
        nm.effects_study({"delay": Rig(delay=1e-3)})
    with pytest.raises(ValueError, match="tasks"):
        nm.effects_study(SMALL, tasks=("ramp",))
    with pytest.raises(ValueError, match="phases is empty"):
        nm.effects_study(SMALL, phases=())
