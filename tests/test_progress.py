"""The progress line of the long tools: every tenth of the loop, with the time left at the pace so far."""

from __future__ import annotations

from legged_lab.utils.progress import Progress


def test_progress_prints_every_tenth_with_the_time_left_at_the_pace_so_far():
    now, lines = [100.0], []
    shown = Progress(200, "playing 16 worlds", emit=lines.append, clock=lambda: now[0])
    for step in range(200):
        now[0] += 0.5 if step < 100 else 1.5  # the second half is three times slower
        shown.advance()
    assert len(lines) == 10
    assert lines[0] == "playing 16 worlds: 20/200 steps, 10 s, about 90 s left"  # 10 s for 20: 90 s for 180
    assert lines[4] == "playing 16 worlds: 100/200 steps, 50 s, about 50 s left"
    assert lines[5] == "playing 16 worlds: 120/200 steps, 80 s, about 53 s left"  # 80 s for 120: 53 s for 80
    assert lines[-1] == "playing 16 worlds: 200/200 steps, 200 s, done"


def test_progress_of_fewer_steps_than_tenths_prints_each_and_the_end():
    lines = []
    shown = Progress(3, "evaluating", unit="episodes", emit=lines.append, clock=lambda: 0.0)
    shown.advance(2)
    shown.advance()
    assert [line.split(", ")[0] for line in lines] == ["evaluating: 2/3 episodes", "evaluating: 3/3 episodes"]
    assert lines[-1].endswith("done")
