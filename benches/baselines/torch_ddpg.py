"""The DDPG training step of `cargo bench --bench ddpg -- steps` in PyTorch, for a speed ratio
measured under the same machine load (not Keras: TensorFlow is not needed for this one).

The same networks as spotlang's agent (the Keras DDPG tutorial's, with H hidden units): actor
3 -> H -> H -> 1 (tanh, x2), critic state 3 -> 16 -> 32, action 1 -> 32, concatenated
64 -> H -> H -> 1; Adam for both, soft target updates (tau 0.005), batch 64, one thread, f32.
One "episode" is 200 environment steps, each a batch-1 policy forward plus one critic and one
actor update; the environment itself (a few flops) is left out, so the figure is the
framework's cost of the agent's arithmetic. Prints s/episode (best and median of 5 rounds, by
process CPU time) per H and activation.

Usage: python3 benches/baselines/torch_ddpg.py [--quick]
"""

import sys
import time

import torch
from torch import nn


def actor(h, act):
    return nn.Sequential(nn.Linear(3, h), act(), nn.Linear(h, h), act(), nn.Linear(h, 1), nn.Tanh())


class Critic(nn.Module):
    def __init__(self, h, act):
        super().__init__()
        self.state = nn.Sequential(nn.Linear(3, 16), act(), nn.Linear(16, 32), act())
        self.action = nn.Sequential(nn.Linear(1, 32), act())
        self.out = nn.Sequential(nn.Linear(64, h), act(), nn.Linear(h, h), act(), nn.Linear(h, 1))

    def forward(self, s, a):
        return self.out(torch.cat([self.state(s), self.action(a)], dim=1))


def soft_update(target, source, tau=0.005):
    with torch.no_grad():
        for t, s in zip(target.parameters(), source.parameters()):
            t.mul_(1.0 - tau).add_(s, alpha=tau)


def episode(nets, buf, steps=200, batch=64, gamma=0.99):
    a_w, a_t, c_w, c_t, a_opt, c_opt = nets
    states, actions, rewards, nexts = buf
    obs = states[:1]
    for _ in range(steps):
        with torch.no_grad():
            a_w(obs)
        idx = torch.randint(0, states.shape[0], (batch,))
        s, a, r, s2 = states[idx], actions[idx], rewards[idx], nexts[idx]
        with torch.no_grad():
            y = r + gamma * c_t(s2, a_t(s2))
        c_loss = ((y - c_w(s, a)) ** 2).mean()
        c_opt.zero_grad(set_to_none=True)
        c_loss.backward()
        c_opt.step()
        a_loss = -c_w(s, a_w(s)).mean()
        a_opt.zero_grad(set_to_none=True)
        a_loss.backward()
        a_opt.step()
        soft_update(a_t, a_w)
        soft_update(c_t, c_w)


def main():
    quick = "--quick" in sys.argv
    torch.set_num_threads(1)
    torch.manual_seed(1)
    n = 10_000
    buf = (torch.randn(n, 3), torch.rand(n, 1) * 4 - 2, -torch.rand(n, 1) * 16, torch.randn(n, 3))
    print(f"torch {torch.__version__}, threads {torch.get_num_threads()}")
    print("H    act     cpu best  cpu median  (s per 200-step episode, process CPU time)")
    for h, act, name in [(8, nn.ReLU, "relu"), (64, nn.ReLU, "relu"), (64, nn.SiLU, "swish"),
                         (256, nn.ReLU, "relu"), (256, nn.SiLU, "swish")]:
        a_w, a_t = actor(h, act), actor(h, act)
        c_w, c_t = Critic(h, act), Critic(h, act)
        a_t.load_state_dict(a_w.state_dict())
        c_t.load_state_dict(c_w.state_dict())
        nets = (a_w, a_t, c_w, c_t, torch.optim.Adam(a_w.parameters(), 1e-3),
                torch.optim.Adam(c_w.parameters(), 2e-3))
        episode(nets, buf, steps=20)  # warm-up
        rounds = []
        for _ in range(2 if quick else 5):
            t = time.process_time()
            episode(nets, buf)
            rounds.append(time.process_time() - t)
        rounds.sort()
        print(f"{h:<4} {name:<7} {rounds[0]:8.4f}  {rounds[len(rounds) // 2]:10.4f}")


if __name__ == "__main__":
    main()
