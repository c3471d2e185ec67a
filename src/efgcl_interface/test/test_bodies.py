import numpy as np
import torch

from efgcl_interface.bodies import payload_inertia


def test_payload_inertia_is_the_parallel_axis_sum():
    mass, com, inertia = payload_inertia(4.0, np.zeros(3), np.array([0.1, 0.2, 0.3]), 1.0, np.array([0.5, 0.0, 0.0]))
    assert mass == 5.0
    np.testing.assert_allclose(com, [0.1, 0.0, 0.0])  # (4 * 0 + 1 * 0.5) / 5
    # about the new centre: 4 kg 0.1 m away and 1 kg 0.4 m away, about the y and z axes; none about x
    np.testing.assert_allclose(inertia, [0.1, 0.2 + 4 * 0.01 + 0.16, 0.3 + 4 * 0.01 + 0.16])


def test_payload_inertia_batched_is_each_body_alone_in_numpy_and_torch():
    # the training env adds a payload to one body of every env at once; the drivers add it to one body
    rng = np.random.default_rng(0)
    mass, payload = rng.uniform(1, 5, 6), rng.uniform(0, 2, 6)
    com, inertia, offset = rng.normal(0, 0.1, (6, 3)), rng.uniform(0.01, 0.1, (6, 3)), np.array([0.1, -0.05, 0.02])
    batched = payload_inertia(mass, com, inertia, payload, offset)
    on_torch = payload_inertia(*(torch.as_tensor(a) for a in (mass, com, inertia, payload, offset)))
    for i in range(6):
        alone = payload_inertia(float(mass[i]), com[i], inertia[i], float(payload[i]), offset)
        for got, want, t in zip(batched, alone, on_torch):
            np.testing.assert_allclose(got[i], want, rtol=1e-12)
            np.testing.assert_allclose(t[i].numpy(), want, rtol=1e-12)
    # no payload: the body unchanged
    same = payload_inertia(mass, com, inertia, np.zeros(6), offset)
    np.testing.assert_allclose(same[1], com)
    np.testing.assert_allclose(same[2], inertia)
