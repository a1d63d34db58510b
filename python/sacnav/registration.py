"""The environments sacnav registers with Gymnasium."""

from __future__ import annotations


def register_envs() -> None:
    """Registers ``sacnav/Easy-v0`` (``configs/easy.toml``: small homes, starts 1.5-4 m from
    the goal) and ``sacnav/ObjectNav-v0`` (``configs/paper.toml``: the paper's task), each as
    a single env (``gymnasium.make``) and a vector env (``gymnasium.make_vec``)."""
    import gymnasium

    for env_id, preset in (("sacnav/Easy-v0", "easy"), ("sacnav/ObjectNav-v0", "paper")):
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(
            id=env_id,
            entry_point="sacnav.env:NavEnv",
            vector_entry_point="sacnav.vector_env:NavVectorEnv",
            kwargs={"config": preset},
            disable_env_checker=False,
        )
