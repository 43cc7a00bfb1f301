"""What every LGPF launch file does with its `namespace` argument (plain Python, no launch import)."""


def swarm_namespace(text: str) -> tuple[str, list[tuple[str, str]]]:
    """('' or '/<name>', remappings) for a swarm pushed into the namespace `text` ('' = none): nodes on
    sim time follow that swarm's clock (<namespace>/clock, where its sim node publishes), not another's."""
    name = text.strip('/')
    if not name:
        return '', []
    return f'/{name}', [('/clock', f'/{name}/clock')]
