"""Blocked De Moivre: a short recurrence for the powers, a shorter one for the anchors.

    P_j = Z^j, j = 0..B   by P_j = P_{j-1} Z                     (B steps)
    W_m = Z^(mB)          by W_m = W_{m-1} P_B                    (M = ceil((k+1)/B) steps)
    Z_(mB+j) = W_m P_j;   I(n) = Ia Re(Z_n) + It Im(Z_n)          (one product a pixel)

Per pixel it keeps the paper's cost (one complex multiplication, one 2-term dot product:
six multiplications, no division, square root or trigonometric call) but its sequential
chain is B + M steps instead of k, and its inner block is one wide parallel product.
Its rounding differs from ``demoivre``'s: both recurrences drift with |Z| = 1 + eta
(|W_m| = |P_B|^m), so the error still grows like k u, plus one product's rounding.
Sources: Hast, Barrera & Bengtsson, WSCG 2003 (the recurrence); the blocking is the
usual two-level form of a linear recurrence (Blelloch, CMU-CS-90-190, sec. 1.4).

On the jax backend (CPU) it runs as the native kernel ``blocked`` (accuracy/native/
recur.cc), the same products with XLA's fused multiply-adds for weights of shape (C, S)
with C S > 1; for a lone single-channel scanline XLA fuses others (within two ulps).
"""

from __future__ import annotations

BLOCK = 16      # one AVX-512 vector of float32 per (scanline, anchor) row


def block_size(n: int) -> int:
    """B for n = k+1 samples: 16, or n when shorter.

    Measured on the 2-core AVX-512 machine (jax 0.10, 4096 x 1025, float32): B = 16 with
    the last block cut took 6.9 ms against 12.0 ms for B = 25 and 41 (which divide 1025)
    and 8.3 ms for B = 32; the row of 16 is one vector.
    """
    return min(n, BLOCK)


def demoivre_blocked(wa, wt, cos_phi, sin_phi, steps, *, bk, fmt):
    out = bk.native("blocked", (wa, wt, cos_phi, sin_phi), steps)
    if out is not None:     # the same formula in one native kernel (accuracy.native)
        return out
    xp = bk.xp
    n = steps + 1
    B = block_size(n)
    M = -(-n // B)
    one = xp.ones_like(cos_phi)
    zero = 0.0 * one

    def power(z):
        zr, zi = z
        zr, zi = zr * cos_phi - zi * sin_phi, zr * sin_phi + zi * cos_phi
        return (zr, zi), xp.stack([zr, zi])

    pw = bk.recur(power, (one, zero), B)                       # Z^1..Z^B: (B, 2, S)
    pr = xp.concatenate([one[None], pw[: B - 1, 0]])           # Z^0..Z^(B-1): (B, S)
    pi = xp.concatenate([zero[None], pw[: B - 1, 1]])
    br, bi = pw[B - 1, 0], pw[B - 1, 1]                        # Z^B

    def anchor(w):
        wr, wi = w
        return (wr * br - wi * bi, wr * bi + wi * br), xp.stack([wr, wi])

    an = bk.recur(anchor, (one, zero), M)                      # W_0..W_(M-1): (M, 2, S)
    ar = xp.moveaxis(an[:, 0], 0, -1)[..., :, None]            # (S, M, 1)
    ai = xp.moveaxis(an[:, 1], 0, -1)[..., :, None]
    pr = xp.moveaxis(pr, 0, -1)[..., None, :]                  # (S, 1, B)
    pi = xp.moveaxis(pi, 0, -1)[..., None, :]
    zr = ar * pr - ai * pi                                     # Z_(mB+j): (S, M, B)
    zi = ar * pi + ai * pr
    out = wa[..., None, None] * zr + wt[..., None, None] * zi  # (..., S, M, B)
    out = out.reshape(out.shape[:-2] + (M * B,))
    return out if M * B == n else out[..., :n]
