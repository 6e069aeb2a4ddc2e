"""The job queue's order in a chained campaign: the chain with the most work left goes first, so the
longest chain, which sets the wall time, never waits behind a shorter one."""
from __future__ import annotations

import heapq

from tmpd.rig.campaign.executor import Job, JobQueue


def chains(lengths: dict[str, int]) -> list[Job]:
    """Jobs ``A0, A1, ...``: each chain's job k waits for job k - 1, listed level by level (every
    chain's first job before any second one)."""
    jobs = []
    for k in range(max(lengths.values())):
        for name, n in lengths.items():
            if k < n:
                jobs.append(Job(f"{name}{k}", {}, 0, f"{name}{k}", f"{name}{k - 1}" if k else None))
    return jobs


def test_an_unchained_queue_keeps_the_order_given():
    q = JobQueue([Job(f"p{i}", {}, 0, "") for i in range(5)])
    assert not q.prioritised
    q.release("p0", [], cost=100.0)  # costs change nothing without chains
    assert [q.popleft().key for _ in range(5)] == [f"p{i}" for i in range(5)]


def test_the_chain_with_most_work_left_goes_first():
    q = JobQueue(chains({"A": 4, "B": 4, "C": 4}))
    assert q.prioritised
    assert [q.popleft().key for _ in range(3)] == ["A0", "B0", "C0"]  # nothing known: order given
    for key, cost in (("B0", 1.0), ("A0", 10.0), ("C0", 5.0)):
        q.release(key, [], cost)
    job = q.popleft()
    assert job.key == "A1" and q.work_left(job) == 3 * 10.0
    assert [q.popleft().key for _ in range(2)] == ["C1", "B1"]


def test_a_chain_not_started_is_estimated_at_the_mean_cost():
    q = JobQueue(chains({"A": 3, "D": 5}))
    assert q.popleft().key == "A0"
    q.release("A0", [], 10.0)
    # A: 2 jobs left at 10 s; D: 5 jobs at the mean of what ran (10 s)
    assert [q.popleft().key for _ in range(2)] == ["D0", "A1"]


def test_previous_result_and_a_job_put_back_first():
    q = JobQueue(chains({"A": 2, "B": 2}))
    a0 = q.popleft()
    q.appendleft(a0)
    assert q.popleft() is a0 and q.popleft().key == "B0"
    q.release("A0", [{"y": 1}], 2.0)
    q.release("B0", [{"y": 2}], 1.0)
    a1 = q.popleft()
    assert a1.key == "A1" and a1.point["previous"] == [{"y": 1}]


def makespan(lengths: dict[str, int], cost: dict[str, float], workers: int, prioritised: bool) -> float:
    """Wall time of the chains on ``workers`` workers, each job of chain X taking ``cost[X]`` (s),
    a free worker taking the queue's next ready job (``prioritised``) or the longest-ready one."""
    q = JobQueue(chains(lengths))
    q.prioritised = prioritised
    t, running, free = 0.0, [], workers
    while q or running:
        while q and free:
            job = q.popleft()
            heapq.heappush(running, (t + cost[job.key[0]], job.key))
            free -= 1
        t, key = heapq.heappop(running)
        free += 1
        q.release(key, [], cost[key[0]])
    return t


def test_the_longest_chain_sets_the_wall_time_not_the_order():
    # Fig. 11's shape: three chains of particle searches of 20 levels, one costing about twice the
    # others per level, and three cheap chains (closed-form), on two workers
    lengths = {k: 20 for k in "ABCDEF"}
    cost = {"A": 0.01, "B": 1.0, "C": 0.01, "D": 0.01, "E": 2.0, "F": 1.0}
    total = sum(lengths[k] * cost[k] for k in lengths)
    bound = max(total / 2, 20 * 2.0)  # neither the two cores' share nor the longest chain can be beaten
    fifo = makespan(lengths, cost, 2, prioritised=False)
    best = makespan(lengths, cost, 2, prioritised=True)
    assert best <= 1.03 * bound < fifo
