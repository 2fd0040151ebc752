"""Message handling (``lower/messages.py``) on a few hand-made edges."""

import numpy as np

from ehgrn.lower.messages import Detections, Inbox, NeighbourMemory, merge_sightings


def test_no_detections_is_empty_but_knows_how_many_items_exist():
    none = Detections.none()
    assert len(none) == 0 and none.count == 0
    assert none.positions.shape == (0, 2)
    assert Detections.none(3).count == 3


def _memory():
    """Robot 0 heard 1 and 2, robot 1 heard 0, robot 2 heard 1."""
    memory = NeighbourMemory(3, 1.0, ("claim",))
    inbox = Inbox(
        senders=np.array([1, 2, 0, 1]),
        receivers=np.array([0, 0, 1, 2]),
        fields={"claim": np.array([10, 20, 30, 40])},
    )
    memory.update(inbox, 0.0)
    return memory


def test_a_stopped_robot_is_forgotten_by_the_others_and_forgets_them():
    memory = _memory()
    memory.forget(np.array([False, True, False]))
    edges = sorted(zip(memory.receivers.tolist(), memory.senders.tolist(), strict=True))
    assert edges == [(0, 2)]
    assert memory.values["claim"].tolist() == [20]
    assert memory.heard.tolist() == [0.0]


def test_forgetting_nobody_keeps_every_edge_with_its_values():
    memory = _memory()
    memory.forget(np.zeros(3, dtype=bool))
    heard = dict(
        zip(
            zip(memory.receivers.tolist(), memory.senders.tolist(), strict=True),
            memory.values["claim"].tolist(),
            strict=True,
        )
    )
    assert heard == {(0, 1): 10, (0, 2): 20, (1, 0): 30, (2, 1): 40}


def test_sightings_merge_from_a_plain_inbox_keeping_the_freshest():
    """Two targets. Robot 0 knows target 0 from t = 1 s; robot 1 tells it target 0 from
    t = 2 s and target 1 from t = 0.5 s; robot 2 tells it target 1 from t = 0.2 s."""
    stamps = np.array([[1.0, -np.inf], [2.0, 0.5], [-np.inf, 0.2]])
    positions = np.zeros((3, 2, 2))
    positions[0, 0] = [9.0, 9.0]
    told = np.array([[[0.0, 0.0], [0.0, 0.0]], [[1.0, 1.0], [2.0, 2.0]], [[0.0, 0.0], [3.0, 3.0]]])
    inbox = Inbox(
        senders=np.array([1, 2]),
        receivers=np.array([0, 0]),
        fields={"stamp": stamps[[1, 2]], "where": told[[1, 2]]},
    )
    merge_sightings(stamps, positions, inbox, "stamp", "where")
    assert stamps[0].tolist() == [2.0, 0.5]
    assert positions[0].tolist() == [[1.0, 1.0], [2.0, 2.0]]
