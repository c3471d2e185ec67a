"""The estimator's hold for its recorder, without ROS: kept in order while armed, all sent once the recorder is
ready or its time is up, nothing kept when no recorder is waited for."""

from efgcl_estimator.recorder_hold import RecorderHold


class Publisher:
    def __init__(self, name, sent):
        self.name, self.sent = name, sent

    def publish(self, message):
        self.sent.append((self.name, message))


def test_held_in_order_across_publishers_until_the_recorder_is_ready():
    sent, now = [], [0.0]
    odom, tf = Publisher("odom", sent), Publisher("tf", sent)
    hold = RecorderHold(True, "rec", wait_s=10.0, clock=lambda: now[0])
    ready = [False]
    for k in range(3):
        hold.send(odom, k)
        hold.send(tf, k)
        assert hold.poll(lambda: ready[0]) is None
    assert sent == [] and len(hold.held) == 6
    now[0] = 0.25
    ready[0] = True
    said = hold.poll(lambda: ready[0])
    assert said == "'rec' reads the estimates after 0.25 s: 6 held messages sent"
    assert sent == [(name, k) for k in range(3) for name in ("odom", "tf")]
    hold.send(odom, 3)  # from now on at once, and nothing more said
    assert sent[-1] == ("odom", 3) and hold.poll(lambda: False) is None


def test_a_recorder_that_never_comes_holds_for_wait_s_then_everything_goes():
    sent, now = [], [0.0]
    odom = Publisher("odom", sent)
    hold = RecorderHold(True, "rec", wait_s=10.0, clock=lambda: now[0])
    hold.send(odom, 0)
    now[0] = 9.9
    assert hold.poll(lambda: False) is None and sent == []
    now[0] = 10.1
    assert "did not read every estimate topic within 10 s" in hold.poll(lambda: False)
    assert sent == [("odom", 0)] and not hold.holding


def test_no_recorder_named_or_no_wait_holds_nothing_and_arming_again_holds_again():
    sent = []
    odom = Publisher("odom", sent)
    for wait, recorder in ((False, "rec"), (True, "")):
        hold = RecorderHold(wait, recorder, wait_s=10.0)
        hold.send(odom, wait)
        assert not hold.holding
    assert sent == [("odom", False), ("odom", True)]
    hold.arm(True, "rec")  # a campaign names its recorder while the node runs
    hold.send(odom, "held")
    assert sent[-1] == ("odom", True) and hold.held == [(odom, "held")]
    hold.arm(False, "rec")  # turned off: what was kept goes at the next poll
    assert hold.poll(lambda: False) == "hold ended: 1 held messages sent" and sent[-1] == ("odom", "held")
