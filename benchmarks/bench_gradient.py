"""Target 3: cost of the gradient of the range, relative to the range alone.

range = horizontal distance from the release to the root-found landing point,
rtol = atol = 1e-6, ultrastar disc, float64.  Gradients with respect to the
release state (12 components) and to the coefficients (the 11 float fields,
flattened with ``ravel_pytree``; the static model options stay fixed).

Variants (each a prototype on ``_common.local_solve``, the solve of ``simulate``):

* ``reverse``: ``jax.value_and_grad`` with diffrax's default
  ``RecursiveCheckpointAdjoint()`` (what ``simulate`` uses today);
* ``reverse ckpt=K``: ``RecursiveCheckpointAdjoint(checkpoints=K)`` (K = max_steps
  stores every step: no recomputation in the backward pass);
* ``reverse max_steps=M``: the default adjoint with a smaller step budget (its
  checkpoint schedule is sized from ``max_steps``);
* ``jacfwd``: ``diffrax.ForwardMode()`` and ``jax.jacfwd`` (12 or 11 tangents);
* ``jvp``: one directional derivative, ``ForwardMode()`` and ``jax.jvp``;
* ``sensitivity``: forward sensitivity equations (not AD of the solver): the state
  is augmented with S = dy/dθ, ``S' = (∂f/∂y) S + ∂f/∂θ`` evaluated as one vmapped
  ``jax.jvp`` of the vector field per stage, the step-size controller looks at y
  only (same steps as the forward solve), and the landing-time correction
  ``dt*/dθ = −S_z / ż`` is applied at the root-found landing;
* ``public outcomes``: ``value_and_grad`` of ``fj.outcomes(...).range`` (the API as
  it is: a dt = 0.02 s grid, the default adjoint) over ``fj.outcomes`` alone.

Every gradient is compared with the ``reverse`` one (max relative difference).

Usage: ``python benchmarks/bench_gradient.py --mode single|batched|reverse-options [--batch 64]
[--only "reverse,sensitivity"]`` (each mode compiles 7–15 programs, ~20–45 s each on a
loaded 2-core machine: use ``--only`` to run a few).
"""

import argparse

import jax.flatten_util
from _common import (
    compare,
    diffrax,
    fj,
    fmt_times,
    header,
    jax,
    jnp,
    load_line,
    local_range,
    median,
    np,
    optx,
    random_throws,
    release_states,
    tree_cast,
    ultrastar,
)


def make_model():
    coefficients, disc = ultrastar()
    coefficients, disc, environment = tree_cast((coefficients, disc, fj.Environment()), jnp.float64)
    cvec, unravel = jax.flatten_util.ravel_pytree(coefficients)
    return cvec, unravel, disc, environment


def sensitivity_range(y0, cvec, unravel, disc, environment, wrt, rtol=1e-6, atol=1e-6):
    """(range, d range / d θ) by forward sensitivity equations; θ = y0 or cvec."""
    n_theta = 12 if wrt == "state" else cvec.shape[0]
    S0 = jnp.eye(12, dtype=y0.dtype) if wrt == "state" else jnp.zeros((12, n_theta), y0.dtype)
    E = jnp.eye(n_theta, dtype=y0.dtype)

    def f(t, y, cv):
        return fj.vector_field(t, y, (unravel(cv), disc, environment))

    def augmented(t, state, cv):
        y, S = state
        if wrt == "state":
            fy, FS = jax.vmap(
                lambda s: jax.jvp(lambda yy: f(t, yy, cv), (y,), (s,)),
                in_axes=1, out_axes=(None, 1),
            )(S)  # fmt: skip
        else:
            fy, FS = jax.vmap(
                lambda s, e: jax.jvp(lambda yy, cc: f(t, yy, cc), (y, cv), (s, e)),
                in_axes=(1, 1), out_axes=(None, 1),
            )(S, E)  # fmt: skip
        return fy, FS

    side = jnp.where(jnp.cos(y0[7]) >= 0, 1.0, -1.0).astype(y0.dtype)

    def ground(t, y, args, **kwargs):
        return y[0][2]

    def euler(t, y, args, **kwargs):
        return side * jnp.cos(y[0][7]) - fj.EULER_MARGIN

    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(augmented),
        diffrax.Tsit5(),
        t0=0.0,
        t1=30.0,
        dt0=None,
        y0=(y0, S0),
        args=cvec,
        saveat=diffrax.SaveAt(t1=True),
        stepsize_controller=diffrax.PIDController(
            rtol=rtol, atol=atol, norm=lambda state: optx.rms_norm(state[0])
        ),
        event=diffrax.Event((ground, euler), root_finder=optx.Newton(rtol=1e-12, atol=1e-12)),
        max_steps=10_000,
        throw=False,
    )
    t_land, y_land, S_land = sol.ts[0], sol.ys[0][0], sol.ys[1][0]
    f_land = f(t_land, y_land, cvec)
    dt_dtheta = -S_land[2] / f_land[2]
    dy_dtheta = S_land + f_land[:, None] * dt_dtheta[None, :]
    dx, dy = y_land[0] - y0[0], y_land[1] - y0[1]
    R = jnp.sqrt(dx * dx + dy * dy)
    if wrt == "state":
        dy_dtheta = dy_dtheta - jnp.eye(12, dtype=y0.dtype)  # the release point moves too
    return R, (dx * dy_dtheta[0] + dy * dy_dtheta[1]) / R


def variants(mode, cvec, unravel, disc, environment):
    """``{name: (fn(y0, cvec) -> (value, grad) or value, wrt, forward_name)}``."""

    def rng(y0, cv, **kwargs):
        return local_range(y0, unravel(cv), disc, environment, **kwargs)

    def public(y0, cv):
        out = fj.outcomes(
            y0, unravel(cv), disc, environment, rtol=1e-6, atol=1e-6, t_end=30.0, dt=0.02
        )
        return out.range

    def vg(wrt, **kwargs):
        argnum = 0 if wrt == "state" else 1
        return jax.value_and_grad(lambda y, c: rng(y, c, **kwargs), argnums=argnum)

    def jacfwd(wrt):
        argnum = 0 if wrt == "state" else 1
        fwd = diffrax.ForwardMode()
        return jax.jacfwd(lambda y, c: rng(y, c, adjoint=fwd), argnums=argnum)

    def jvp(wrt):
        fwd = diffrax.ForwardMode()
        if wrt == "state":
            return lambda y, c: jax.jvp(
                lambda yy: rng(yy, c, adjoint=fwd), (y,), (jnp.ones_like(y),)
            )
        return lambda y, c: jax.jvp(lambda cc: rng(y, cc, adjoint=fwd), (c,), (jnp.ones_like(c),))

    def sens(wrt):
        return lambda y, c: sensitivity_range(y, c, unravel, disc, environment, wrt)

    out = {"forward": (rng, None, None)}
    if mode == "reverse-options":
        out["reverse (default)"] = (vg("state"), "state", "forward")
        for k in (16, 128, 10_000):  # 10_000 = max_steps: every step stored, no recomputation
            ckpt = diffrax.RecursiveCheckpointAdjoint(checkpoints=k)
            out[f"reverse ckpt={k}"] = (vg("state", adjoint=ckpt), "state", "forward")
        for m in (2048, 4096):
            out[f"reverse max_steps={m}"] = (vg("state", max_steps=m), "state", "forward")
        return out
    every_step = diffrax.RecursiveCheckpointAdjoint(checkpoints=10_000)  # = max_steps
    for wrt in ("state", "coef"):
        out[f"reverse (default) [{wrt}]"] = (vg(wrt), wrt, "forward")
        out[f"reverse ckpt=10000 [{wrt}]"] = (vg(wrt, adjoint=every_step), wrt, "forward")
        out[f"jacfwd ForwardMode [{wrt}]"] = (jacfwd(wrt), wrt, "forward")
        if mode == "single":
            out[f"jvp, 1 tangent [{wrt}]"] = (jvp(wrt), None, "forward")
        out[f"sensitivity [{wrt}]"] = (sens(wrt), wrt, "forward")
    if mode == "single":
        out["public outcomes: forward"] = (public, None, None)
        out["public outcomes: reverse [state]"] = (
            jax.value_and_grad(public),
            "state",
            "public outcomes: forward",
        )
    return out


def gradient_of(result, name):
    if name.startswith("jacfwd"):
        return result
    return result[1]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--mode", choices=("single", "batched", "reverse-options"), default="single"
    )
    parser.add_argument("--batch", type=int, default=64, help="throws in batched mode")
    parser.add_argument("--repeats", type=int, default=0, help="default: 7 single, 3 batched")
    parser.add_argument(
        "--only", default="", help="comma-separated substrings of the variants to run"
    )
    args = parser.parse_args()
    batched = args.mode == "batched"
    repeats = args.repeats or (3 if batched else 7)

    cvec, unravel, disc, environment = make_model()
    y0s = jnp.asarray(release_states(random_throws(max(args.batch, 8))))
    header(
        f"Target 3: gradient cost, mode {args.mode}"
        + (f", vmap over {args.batch} throws" if batched else ", one throw")
    )
    y0 = y0s[: args.batch] if batched else y0s[3]

    fns, meta = {}, {}
    chosen = variants(args.mode, cvec, unravel, disc, environment)
    if args.only:
        keep = [k.strip() for k in args.only.split(",")]
        chosen = {k: v for k, v in chosen.items() if k == "forward" or any(w in k for w in keep)}
    for name, (fn, wrt, fwd_name) in chosen.items():
        if batched:
            fn = jax.vmap(fn, in_axes=(0, None))
        jitted = jax.jit(fn)
        fns[name] = lambda jitted=jitted: jitted(y0, cvec)
        meta[name] = (wrt, fwd_name)
    wall, cpu, results = compare(fns, repeats=repeats)
    print(f"   {load_line()}")

    reference = {}
    for name, (wrt, _) in meta.items():
        if wrt and name.startswith("reverse (default)"):
            reference[wrt] = np.asarray(gradient_of(results[name], name))
    print("\nraw times:")
    for name in fns:
        print(f"   {name:38s} wall {fmt_times(wall[name])}")
        print(f"   {'':38s} CPU  {fmt_times(cpu[name])}")
    print("\ncost / forward (CPU medians; target <= 5):")
    for name, (wrt, fwd_name) in meta.items():
        if fwd_name is None:
            print(f"   {name:38s} {median(cpu[name]) * 1e3:10.2f} ms  (baseline)")
            continue
        ratio = median(cpu[name]) / median(cpu[fwd_name])
        ratio_wall = median(wall[name]) / median(wall[fwd_name])
        note = ""
        if wrt in reference and not name.startswith("reverse (default)"):
            g = np.asarray(gradient_of(results[name], name))
            ref = reference[wrt]
            note = f"  grad rel diff vs reverse {np.max(np.abs(g - ref)) / np.max(np.abs(ref)):.1e}"
        verdict = "met" if ratio <= 5 else "NOT met"
        print(f"   {name:38s} {ratio:6.2f}x CPU ({ratio_wall:5.2f}x wall) {verdict:7s}{note}")


if __name__ == "__main__":
    main()
