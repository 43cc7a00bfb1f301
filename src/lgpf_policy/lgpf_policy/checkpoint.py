"""Actor checkpoints: weights + observation spec in one .npz (with a readable .json beside it),
loadable with numpy alone so the policy nodes do not need torch.

Format (``lgpf-actor/2``): the .npz holds float32 arrays ``l0.weight [H, D]``, ``l0.bias [H]``,
``l1.weight [H, H]``, ``l1.bias [H]``, ``l2.weight [5, H]``, ``l2.bias [5]``, ``obs_scale [D]`` and
``spec`` (the spec as a JSON string). The .json sidecar holds ``{"spec": ..., "training": ...}``
(command, config, CPU-minutes, metrics) for people; loading reads the .npz only. The spec names the
observation the actor was trained on (``observation``: a spec of lgpf_sim.world.observation_kinds.KINDS, with
its ``obs_layout`` in words, and ``sensing_radius`` for the sensed kinds); ``lgpf-actor/1`` files, which have no
such field, are paper/1 actors. ``action_output`` says how the 5 action values come from the logits
(``softmax``, the paper's, where a file does not say; or ``sigmoid``).
"""
from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
from lgpf_sim.world.config import ROBOTS, shipped_observation
from lgpf_sim.world.dynamics import actions_to_offset
from lgpf_sim.world.observation_kinds import KINDS, SPECS, kind_of

FORMAT = "lgpf-actor/2"
READABLE_FORMATS = ("lgpf-actor/1", FORMAT)
UNLABELLED_OBSERVATION = KINDS["paper"].spec
"""The observation of a checkpoint whose spec names none (lgpf-actor/1 files): the paper's."""
LAYERS = ("l0", "l1", "l2")
CHECKPOINT_DIR = Path(__file__).resolve().parent / "data" / "checkpoints"
ACTION_NAMES = ("idle", "right", "left", "up", "down")
ACTOR_OUTPUTS = ("softmax", "sigmoid")
"""How the 5 action values come from the logits (spec "action_output"; lgpf_policy.networks.Actor):
softmax (the paper's; actors that do not say) or sigmoid (each value on its own)."""


class CheckpointError(Exception):
    """A checkpoint file is missing, unreadable or malformed."""


class CheckpointMismatch(CheckpointError, ValueError):
    """A checkpoint's observation spec does not match the configuration it is used with."""


def shipped_checkpoints() -> list[str]:
    """Names of the checkpoints shipped in lgpf_policy/data/checkpoints."""
    return sorted(p.stem for p in CHECKPOINT_DIR.glob("*.npz"))


def default_checkpoint(robots: int | None = None, kind: str | None = None, observation: str | None = None) -> str:
    """The shipped <kind>_* checkpoint for K robots that reads `observation` (an observation kind or its spec;
    None or '': the nodes' default, the shipped actor's for K, lgpf_sim.world.config.shipped_observation): the one whose spec says it serves K (`serves_robots`,
    [lowest, highest]), else <kind>_k<K> when shipped, else the one trained at the nearest robot count among
    those that serve no declared range. kind None: the observation kind's default_actor ('maddpg' names the
    baseline's)."""
    reads = kind_of(observation or shipped_observation(ROBOTS if robots is None else robots)["observation"])
    kind, observation = kind or reads.default_actor, reads.spec
    specs = {n: load_training_info(n).get("spec", {}) for n in shipped_checkpoints() if n.startswith(kind + "_")}
    specs = {n: spec for n, spec in specs.items() if spec.get("observation", UNLABELLED_OBSERVATION) == observation}
    if not specs:
        raise CheckpointError(f"no shipped {kind} checkpoint reading the {observation} observation in {CHECKPOINT_DIR}")
    serving = [n for n, spec in specs.items() if robots is not None and spec.get("serves_robots")
               and spec["serves_robots"][0] <= robots <= spec["serves_robots"][1]]
    if serving:
        return serving[0]
    names = [n for n, spec in specs.items() if not spec.get("serves_robots")]
    if robots is None or f"{kind}_k{robots}" in names:
        return f"{kind}_k{robots}" if robots is not None else (f"{kind}_k10" if f"{kind}_k10" in names else names[0])

    def gap(name):
        trained = specs[name].get("trained_robots") or [0]
        return min(abs(int(t) - robots) for t in trained)
    return min(names, key=gap)


def resolve_checkpoint(path_or_name: str | os.PathLike) -> Path:
    """A path to a .npz, the same path without the suffix, or the name of a shipped checkpoint."""
    p = Path(path_or_name)
    candidates = [p, p.with_name(p.name + ".npz"), CHECKPOINT_DIR / p.name, CHECKPOINT_DIR / (p.name + ".npz")]
    for c in candidates:
        if c.is_file() and c.suffix == ".npz":
            return c
    raise CheckpointError(
        f"no actor checkpoint at {str(path_or_name)!r}; give a path to a .npz file or one of the shipped "
        f"names: {', '.join(shipped_checkpoints()) or '(none shipped yet)'}")


def _get(cfg, key):
    if cfg is None:
        return None
    if isinstance(cfg, dict):
        return cfg.get(key)
    return getattr(cfg, key, None)


class NumpyActor:
    """The shared actor evaluated with numpy: obs [..., D] -> velocity offset u [..., 2].

    Deterministic: u = (a_right - a_left, a_up - a_down) with a = softmax(logits) or sigmoid(logits)
    (the spec's action_output), no sampling."""

    def __init__(self, weights: dict, spec: dict):
        self.spec = dict(spec)
        try:
            self._w = [np.asarray(weights[f"{n}.weight"], dtype=np.float32) for n in LAYERS]
            self._b = [np.asarray(weights[f"{n}.bias"], dtype=np.float32) for n in LAYERS]
        except KeyError as e:
            raise CheckpointError(f"checkpoint lacks the array {e.args[0]!r}") from None
        self.spec.setdefault("observation", UNLABELLED_OBSERVATION)
        if self.spec.setdefault("action_output", "softmax") not in ACTOR_OUTPUTS:
            raise CheckpointError(f"checkpoint action_output {self.spec['action_output']!r} is not one this code "
                                  f"computes ({', '.join(ACTOR_OUTPUTS)})")
        if self.spec["observation"] not in SPECS:
            raise CheckpointError(f"checkpoint observation {self.spec['observation']!r} is not one this code "
                                  f"computes ({', '.join(SPECS)})")
        d = int(self.spec["obs_dim"])
        scale = weights.get("obs_scale")
        self._scale = np.ones(d, np.float32) if scale is None else np.asarray(scale, np.float32)
        if self._w[0].shape[1] != d or self._scale.shape != (d,) or self._w[2].shape[0] != 5:
            raise CheckpointError(
                f"checkpoint arrays do not fit its spec: l0.weight {self._w[0].shape}, obs_scale "
                f"{self._scale.shape}, l2.weight {self._w[2].shape}, spec obs_dim {d}")
        for name, array in self.weights().items():
            if not np.all(np.isfinite(array)):
                raise CheckpointError(f"checkpoint array {name} holds {int((~np.isfinite(array)).sum())} NaN or "
                                      f"infinite values: the actor would answer NaN offsets")

    def weights(self) -> dict:
        """The arrays of the checkpoint (l0..l2 weight/bias, obs_scale), float32."""
        out = {f"{n}.weight": w for n, w in zip(LAYERS, self._w)}
        out.update({f"{n}.bias": b for n, b in zip(LAYERS, self._b)})
        out["obs_scale"] = self._scale
        return out

    @property
    def obs_dim(self) -> int:
        return int(self.spec["obs_dim"])

    @property
    def action(self) -> str:
        """How the actor is meant to act: 'sampled' (Gumbel-softmax, as MADDPG trains it; actors that do
        not say) or 'deterministic' (softmax: actors fitted on their expected offset, lgpf_policy.imitation)."""
        return self.spec.get("action", "sampled")

    @property
    def output(self) -> str:
        """How its 5 action values come from the logits: 'softmax' or 'sigmoid' (ACTOR_OUTPUTS)."""
        return self.spec["action_output"]

    @property
    def observation(self) -> str:
        """The observation spec the actor reads (one of observation_kinds.SPECS)."""
        return self.spec["observation"]

    def logits(self, obs) -> np.ndarray:
        x = np.asarray(obs, dtype=np.float32)
        if x.shape[-1] != self.obs_dim:
            raise CheckpointMismatch(
                f"observation has {x.shape[-1]} values but this actor was trained on {self.obs_dim} "
                f"({self.observation}, k_nearest={self.spec.get('k_nearest')})")
        x = x * self._scale
        for layer in (0, 1):      # in place: the same numbers without two temporaries a layer
            x = x @ self._w[layer].T
            x += self._b[layer]
            np.maximum(x, 0.0, out=x)
        x = x @ self._w[2].T
        x += self._b[2]
        return x

    def probabilities(self, obs, rng: np.random.Generator | None = None) -> np.ndarray:
        """The 5 action values: softmax(logits); with rng, the Gumbel-softmax sample softmax(logits + g)
        the actor was trained with (temperature 1, as in training). A sigmoid actor: sigmoid(logits),
        with rng sigmoid(logits + l), l logistic."""
        z = self.logits(obs)
        if self.output == "sigmoid":
            if rng is not None:
                u = rng.uniform(1e-7, 1.0 - 1e-7, z.shape)
                z = z + np.log(u) - np.log1p(-u)
            return 0.5 * (1.0 + np.tanh(0.5 * z))     # sigmoid without overflow in exp
        if rng is not None:
            z = z - np.log(-np.log(rng.uniform(1e-10, 1.0 - 1e-7, z.shape)))
        z = z - z.max(axis=-1, keepdims=True)
        e = np.exp(z)
        return e / e.sum(axis=-1, keepdims=True)

    def offset(self, obs, rng: np.random.Generator | None = None) -> np.ndarray:
        """obs [K, D] (or [..., D]) -> u [K, 2] in [-1, 1]^2. Deterministic unless rng is given
        (then the exploration policy of training: a Gumbel-softmax sample per robot)."""
        return actions_to_offset(self.probabilities(obs, rng))

    def check_compatible(self, cfg) -> None:
        """Raises CheckpointMismatch when cfg (a WorldConfig, a dict or anything with the attributes
        k_nearest, radius, half_width, observation, sensing_radius) differs from what the actor was
        trained on. A sensed actor sees positions scaled by the half-width, so any arena suits it."""
        problems = []
        kind = _get(cfg, "observation")
        if kind is not None and (KINDS[kind].spec if kind in KINDS else kind) != self.observation:
            problems.append(f"the world computes the {kind!r} observation but the actor reads {self.observation}")
        sensing = _get(cfg, "sensing_radius")
        sensed = kind_of(self.observation).sensed
        if sensed and sensing is not None and not np.isclose(
                float(sensing), float(self.spec["sensing_radius"]), rtol=1e-6):
            problems.append(f"sensing_radius is {sensing} but the actor was trained with "
                            f"sensing_radius={self.spec['sensing_radius']}")
        k = _get(cfg, "k_nearest")
        if k is not None and int(k) != int(self.spec["k_nearest"]):
            problems.append(f"k_nearest is {k} but the actor observes the {self.spec['k_nearest']} nearest "
                            f"goals and robots")
        for key in ("radius",) if sensed else ("radius", "half_width"):
            v = _get(cfg, key)
            if v is not None and not np.isclose(float(v), float(self.spec[key]), rtol=1e-6, atol=1e-9):
                problems.append(f"{key} is {v} but the actor was trained with {key}={self.spec[key]}")
        if problems:
            raise CheckpointMismatch(
                f"checkpoint {self.spec.get('name', '?')!r} does not match this configuration: "
                + "; ".join(problems) + ". Use a checkpoint trained for these settings or change the "
                "world parameters to the checkpoint's.")

    def __repr__(self):
        return (f"NumpyActor(name={self.spec.get('name')!r}, obs_dim={self.obs_dim}, "
                f"trained_robots={self.spec.get('trained_robots')})")


ACTION_MODES = ("sampled", "deterministic")


def make_spec(world_cfg, obs_dim: int, hidden: int, trained_robots, name: str = "", obs_scale=None,
              action: str = "sampled", output: str = "softmax") -> dict:
    """The observation spec saved with an actor; world_cfg is an lgpf_sim WorldConfig (or dict);
    action: how the actor is meant to act (NumpyActor.action); output: how its action values come from
    its logits (NumpyActor.output)."""
    if action not in ACTION_MODES:
        raise ValueError(f"action must be one of {ACTION_MODES}, got {action!r}")
    if output not in ACTOR_OUTPUTS:
        raise ValueError(f"output must be one of {ACTOR_OUTPUTS}, got {output!r}")
    dyn = {k: _get(world_cfg, k) for k in ("dt", "damping", "mass", "sensitivity", "episode_steps")}
    reads = KINDS[_get(world_cfg, "observation") or "paper"]
    extra = {"sensing_radius": float(_get(world_cfg, "sensing_radius"))} if reads.sensed else {}
    return {
        "format": FORMAT,
        "name": name,
        "observation": reads.spec,
        **extra,
        "k_nearest": int(_get(world_cfg, "k_nearest")),
        "radius": float(_get(world_cfg, "radius")),
        "half_width": float(_get(world_cfg, "half_width")),
        "obs_dim": int(obs_dim),
        "obs_layout": reads.layout,
        "action_dim": 5,
        "action": action,
        "action_output": output,
        "actions": list(ACTION_NAMES),
        "hidden": [int(hidden), int(hidden)],
        "activation": "relu",
        "output": f"u = (a_right - a_left, a_up - a_down), a = {output}(logits)",
        "normalisation": {"kind": "scale", "obs_scale": [float(s) for s in (
            np.ones(obs_dim) if obs_scale is None else np.asarray(obs_scale))]},
        "trained_robots": [int(k) for k in trained_robots],
        "dynamics": {k: (float(v) if v is not None else None) for k, v in dyn.items()},
    }


def save_actor(path: str | os.PathLike, weights: dict, spec: dict, training: dict | None = None) -> Path:
    """Writes <path>.npz (+ <path>.json). weights: numpy arrays named as in FORMAT."""
    p = Path(path)
    if p.suffix == ".npz":
        p = p.with_suffix("")
    p.parent.mkdir(parents=True, exist_ok=True)
    arrays = {k: np.asarray(v, dtype=np.float32) for k, v in weights.items()}
    if "obs_scale" not in arrays:
        arrays["obs_scale"] = np.asarray(spec["normalisation"]["obs_scale"], np.float32)
    spec = dict(spec, name=spec.get("name") or p.name)
    NumpyActor(arrays, spec)  # validates shapes before anything is written
    tmp = p.with_name(p.name + ".tmp.npz")
    np.savez(tmp, spec=np.array(json.dumps(spec)), **arrays)
    os.replace(tmp, p.with_suffix(".npz"))
    with open(p.with_suffix(".json"), "w") as f:
        json.dump({"spec": spec, "training": training or {}}, f, indent=1, default=_json_default)
        f.write("\n")
    return p.with_suffix(".npz")


def _json_default(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    return str(o)


def load_actor(path_or_name: str | os.PathLike, cfg=None) -> NumpyActor:
    """Loads an actor with numpy alone. With cfg, also checks it (raises CheckpointMismatch)."""
    p = resolve_checkpoint(path_or_name)
    try:
        with np.load(p, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except Exception as e:  # zipfile/format errors have many types
        raise CheckpointError(f"cannot read actor checkpoint {p}: {e}") from e
    if "spec" not in arrays:
        raise CheckpointError(f"{p} has no 'spec' entry: not an {FORMAT} checkpoint")
    try:
        spec = json.loads(str(arrays.pop("spec")))
    except json.JSONDecodeError as e:
        raise CheckpointError(f"{p}: the spec is not valid JSON ({e})") from e
    if spec.get("format") not in READABLE_FORMATS:
        raise CheckpointError(f"{p} has format {spec.get('format')!r}; this code reads "
                              f"{' and '.join(READABLE_FORMATS)}")
    actor = NumpyActor(arrays, spec)
    if cfg is not None:
        actor.check_compatible(cfg)
    return actor


def load_training_info(path_or_name) -> dict:
    """The .json sidecar's content ({} when there is none)."""
    p = resolve_checkpoint(path_or_name).with_suffix(".json")
    if not p.is_file():
        return {}
    with open(p) as f:
        return json.load(f)
