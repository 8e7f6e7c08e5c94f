#!/usr/bin/python3
"""The DDPGfD update of learner/ddpgfd_update.cc in PyTorch, for bench/run learner.

Same networks (ReLU MLPs, tanh actor output, critic on [s; a]), same losses
(L1 + lambda1 Ln + lambda2 L2 with IS weights; -Q(s, pi(s)) + lambda2 L2), both
computed from the parameters at the start of the update, Adam on both, the
same priorities (delta_1^2 + lambda3 |grad_a Q(s, a)|^2 + eps + eps_D, at the stored action) and
a hard target copy every 100 updates. Prints one JSON line: updates_per_s.

Needs Debian's python3-torch (`scripts/setup --bench`).
"""
import argparse
import json
import os
import sys
import time


nn = None  # torch.nn, imported in main() after the thread settings


def mlp(sizes, tanh_out, layer_norm=False):
    layers = []
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        if i < len(sizes) - 2:
            if layer_norm:  # as nn/mlp.h: per sample, no learned gain or bias, before the ReLU
                layers.append(nn.LayerNorm(sizes[i + 1], elementwise_affine=False))
            layers.append(nn.ReLU())
    if tanh_out:
        layers.append(nn.Tanh())
    return nn.Sequential(*layers)


def l2_half(net):
    return 0.5 * sum((m.weight ** 2).sum() for m in net if isinstance(m, nn.Linear))


def main():
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--seconds", type=float, default=2.0)
    p.add_argument("--batch", type=int, default=256)
    p.add_argument("--obs", type=int, default=42)
    p.add_argument("--act", type=int, default=7)
    p.add_argument("--hidden", type=int, default=256)
    p.add_argument("--layer-norm", action="store_true", help="layer norm in the critic's hidden layers")
    args = p.parse_args()
    # The matrix products run in OpenBLAS (the system BLAS behind Debian's
    # torch), which must be told its thread count before it loads. torch's own
    # pool stays at one: at these sizes its elementwise work gains nothing from
    # threads, and two spinning pools on two cores fell to 25 updates/s (the
    # fastest torch setting measured here is the one used).
    os.environ["OPENBLAS_NUM_THREADS"] = str(args.threads)
    import torch
    global nn
    from torch import nn
    torch.set_num_threads(1)
    torch.manual_seed(1)
    gamma, lam1, lam2, lam3, eps, eps_d = 0.97, 1.0, 1e-5, 1.0, 1e-3, 0.1
    h = args.hidden
    actor = mlp([args.obs, h, h, args.act], True)
    critic = mlp([args.obs + args.act, h, h, 1], False, args.layer_norm)
    target_actor = mlp([args.obs, h, h, args.act], True)
    target_critic = mlp([args.obs + args.act, h, h, 1], False, args.layer_norm)
    target_actor.load_state_dict(actor.state_dict())
    target_critic.load_state_dict(critic.state_dict())
    actor_opt = torch.optim.Adam(actor.parameters(), lr=1e-3)
    critic_opt = torch.optim.Adam(critic.parameters(), lr=1e-3)

    B = args.batch
    s, s1, sn = (torch.rand(B, args.obs) * 2 - 1 for _ in range(3))
    a = torch.rand(B, args.act) * 2 - 1
    r, rn = torch.rand(B) * 2 - 1, torch.rand(B) * 2 - 1
    gamma_n = torch.full((B,), 0.74)
    idx = torch.arange(B)
    done = (idx % 17 == 0).float()
    n_done = (idx % 5 == 0).float()
    demo = (idx % 4 == 0).float()
    w = 0.5 + 0.5 * torch.rand(B)
    updates = 0

    def update():
        nonlocal updates
        with torch.no_grad():
            q1_t = r + gamma * (1 - done) * target_critic(torch.cat([s1, target_actor(s1)], 1)).squeeze(1)
            qn_t = rn + gamma_n * (1 - n_done) * target_critic(torch.cat([sn, target_actor(sn)], 1)).squeeze(1)
        a_in = a.clone().requires_grad_(True)
        q = critic(torch.cat([s, a_in], 1)).squeeze(1)
        td1, tdn = q1_t - q, qn_t - q
        critic_loss = (w * td1 ** 2).mean() + lam1 * (0.5 * w * tdn ** 2).mean() + lam2 * l2_half(critic)
        pi = actor(s)
        q_pi = critic(torch.cat([s, pi], 1)).squeeze(1)
        actor_loss = -q_pi.mean() + lam2 * l2_half(actor)
        critic_params, actor_params = list(critic.parameters()), list(actor.parameters())
        (grad_a,) = torch.autograd.grad(q.sum(), a_in, retain_graph=True)  # grad_a Q(s_i, a_i), for the priorities
        critic_grads = torch.autograd.grad(critic_loss, critic_params)
        actor_grads = torch.autograd.grad(actor_loss, actor_params)
        for prm, g in zip(critic_params, critic_grads):
            prm.grad = g
        for prm, g in zip(actor_params, actor_grads):
            prm.grad = g
        critic_opt.step()
        actor_opt.step()
        with torch.no_grad():
            grad_a_sq = grad_a.pow(2).sum(1)
            priorities = td1 ** 2 + lam3 * grad_a_sq + eps + eps_d * demo
        updates += 1
        if updates % 100 == 0:
            target_actor.load_state_dict(actor.state_dict())
            target_critic.load_state_dict(critic.state_dict())
        return priorities

    for _ in range(20):  # warm-up
        update()
    n, start = 0, time.perf_counter()
    while time.perf_counter() - start < args.seconds:
        update()
        n += 1
    elapsed = time.perf_counter() - start
    print(json.dumps({"updates_per_s": n / elapsed, "threads": args.threads, "torch": torch.__version__}))


if __name__ == "__main__":
    main()
