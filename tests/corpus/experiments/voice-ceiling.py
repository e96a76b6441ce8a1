#!/usr/bin/python3
"""How much of the face the voice can predict on a generated corpus, with and
without the discrete state path (docs/results.md, experiment log item 13).

An offline experiment, not a test: needs python3-numpy and the output of
    vp-eval CORPUS --dump DUMP
(raw features, oracle states and the analyzer's posteriors of the entropic
puppet per utterance). It trains a one-hidden-layer ReLU network (numpy,
Adam, dropout) from z-scored voice frames t-8..t+8 to the 68 landmarks, and
reports eq. 7 (Err) on the held-out splits for
  - the network's landmarks directly (a nonlinear regression),
  - the network's landmarks pushed through the facial states: PCA to 20 dims,
    per-state full Gaussians fitted on cross-fitted training predictions,
    forward-backward with the puppet's transition matrix, posterior mean of
    the states' mean faces,
  - the puppet's own posteriors with the same posterior mean of state means.
Usage: voice-ceiling.py DUMP CORPUS [hidden] [epochs] [seed]
"""
import os
import sys

import numpy as np


def load(dump, corpus):
    utts = []
    for line in open(os.path.join(dump, 'index.tsv')):
        uid, split, T, V, K = line.rstrip('\n').split('\t')
        T, V, K = int(T), int(V), int(K)
        raw = np.fromfile(os.path.join(dump, uid + '.raw'), np.float32).reshape(T, V)
        post = np.fromfile(os.path.join(dump, uid + '.post'), np.float32).reshape(T, K)
        st = np.loadtxt(os.path.join(dump, uid + '.states'), dtype=int).reshape(T, 2)
        pts = np.loadtxt(os.path.join(corpus, uid + '.csv'), delimiter=',', skiprows=1)[:T, 6:]
        utts.append(dict(id=uid, split=split, raw=raw.astype(float), post=post.astype(float),
                         orc=st[:, 0], pts=pts))
    lines = open(os.path.join(dump, 'hmm.txt')).read().split('\n')
    K = int(lines[0])
    pi = np.array(lines[1].split(), float)
    A = np.array([l.split() for l in lines[2:2 + K]], float)
    return utts, pi, A


def err(utts, preds, mean):
    """eq. 7 as a ratio of sums over the utterances, relative to the mean face"""
    num = den = 0.0
    for u, p in zip(utts, preds):
        x, y = u['pts'] - mean, p - mean
        num += ((x - y) ** 2).sum()
        den += ((x + y) ** 2).sum()
    return num / den


def splice(X, offsets):
    T = len(X)
    return np.concatenate([X[np.clip(np.arange(T) + o, 0, T - 1)] for o in offsets], 1)


def train_net(X, Y, hidden, epochs, seed, drop=0.3, wd=1e-4, lr=1e-3, batch=128):
    rng = np.random.default_rng(seed)
    D, out = X.shape[1], Y.shape[1]
    ps = [rng.normal(0, np.sqrt(2 / D), (D, hidden)), np.zeros(hidden),
          rng.normal(0, np.sqrt(1 / hidden), (hidden, out)), np.zeros(out)]
    m1 = [np.zeros_like(p) for p in ps]
    m2 = [np.zeros_like(p) for p in ps]
    it = 0
    for _ in range(epochs):
        perm = rng.permutation(len(X))
        for i in range(0, len(perm), batch):
            idx = perm[i:i + batch]
            x, y = X[idx], Y[idx]
            h = np.maximum(x @ ps[0] + ps[1], 0) * ((rng.random((len(idx), hidden)) > drop) / (1 - drop))
            g = (h @ ps[2] + ps[3] - y) / len(idx)
            gh = g @ ps[2].T
            gh[h <= 0] = 0
            grads = [x.T @ gh + wd * ps[0], gh.sum(0), h.T @ g + wd * ps[2], g.sum(0)]
            it += 1
            for k, gr in enumerate(grads):
                m1[k] = 0.9 * m1[k] + 0.1 * gr
                m2[k] = 0.999 * m2[k] + 0.001 * gr * gr
                ps[k] -= lr * (m1[k] / (1 - 0.9 ** it)) / (np.sqrt(m2[k] / (1 - 0.999 ** it)) + 1e-8)
    return lambda Z: np.maximum(Z @ ps[0] + ps[1], 0) @ ps[2] + ps[3]


def forward_backward(logb, pi, A):
    T, K = logb.shape
    la = np.log(A + 1e-300)
    alpha = np.zeros((T, K))
    beta = np.zeros((T, K))
    alpha[0] = np.log(pi + 1e-300) + logb[0]
    for t in range(1, T):
        alpha[t] = np.logaddexp.reduce(alpha[t - 1][:, None] + la, 0) + logb[t]
    for t in range(T - 2, -1, -1):
        beta[t] = np.logaddexp.reduce(la + (logb[t + 1] + beta[t + 1])[None, :], 1)
    g = alpha + beta
    g = np.exp(g - g.max(1, keepdims=True))
    return g / g.sum(1, keepdims=True)


def main():
    dump, corpus = sys.argv[1], sys.argv[2]
    hidden = int(sys.argv[3]) if len(sys.argv) > 3 else 128
    epochs = int(sys.argv[4]) if len(sys.argv) > 4 else 30
    seed = int(sys.argv[5]) if len(sys.argv) > 5 else 1
    utts, pi, A = load(dump, corpus)
    K = len(pi)
    train = [u for u in utts if u['split'] == 'train']
    P = np.concatenate([u['pts'] for u in train])
    O = np.concatenate([u['orc'] for u in train])
    mean = P.mean(0)
    state_face = np.array([P[O == j].mean(0) if (O == j).any() else mean for j in range(K)])
    R = np.concatenate([u['raw'] for u in train])
    fm, fs = R.mean(0), R.std(0) + 1e-9
    offsets = range(-8, 9)
    X = {u['id']: splice((u['raw'] - fm) / fs, offsets) for u in utts}

    def fit(us, s):
        return train_net(np.concatenate([X[u['id']] for u in us]),
                         (np.concatenate([u['pts'] for u in us]) - mean) / 0.01, hidden, epochs, s)

    net = fit(train, seed)
    # cross-fitted training predictions (even / odd sentences) for the state Gaussians
    sent = lambda u: int(u['id'].split('_s')[1]) % 2
    half = [fit([u for u in train if sent(u) == k], seed + 1 + k) for k in (0, 1)]
    F = {u['id']: (half[1 - sent(u)] if u['split'] == 'train' else net)(X[u['id']]) * 0.01 + mean
         for u in utts}
    Ftr = np.concatenate([F[u['id']] for u in train])
    fmu = Ftr.mean(0)
    basis = np.linalg.svd(Ftr - fmu, full_matrices=False)[2][:20].T
    Z = {k: (v - fmu) @ basis for k, v in F.items()}
    Ztr = np.concatenate([Z[u['id']] for u in train])
    gauss = []
    for j in range(K):
        zj = Ztr[O == j] if (O == j).sum() > 22 else Ztr
        C = np.cov(zj.T) + 1e-3 * np.eye(20)
        gauss.append((zj.mean(0), np.linalg.inv(C), -0.5 * np.linalg.slogdet(C)[1]))

    def logb(z):
        return np.stack([c - 0.5 * np.einsum('ti,ij,tj->t', z - m, Ci, z - m) for m, Ci, c in gauss], 1)

    for split in ('test-sentence', 'test-voice'):
        us = [u for u in utts if u['split'] == split]
        direct = [F[u['id']] for u in us]
        via_states = [forward_backward(logb(Z[u['id']]), pi, A) @ state_face for u in us]
        puppet = [u['post'] @ state_face for u in us]
        print('%s: network landmarks %.3f | network through the states %.3f | '
              'puppet posteriors, same state means %.3f'
              % (split, err(us, direct, mean), err(us, via_states, mean), err(us, puppet, mean)))


if __name__ == '__main__':
    main()
