"""
The shipped RViz config and Foxglove layout, rewritten for a namespace.

config/mount_analysis.rviz and config/foxglove_layout.json name the node's topics as
``/mount_analysis/...``; under a namespace (``namespace:=left`` of the launch file) the node's
topics are ``/left/mount_analysis/...``. :func:`write_view` writes a copy with every such
topic name prefixed by the namespace, as nav2_bringup rewrites its RViz config.
"""

from __future__ import annotations

from pathlib import Path
import re

NODE_TOPIC_PREFIX = '/mount_analysis/'
RVIZ_CONFIG = 'mount_analysis.rviz'
FOXGLOVE_LAYOUT = 'foxglove_layout.json'
# A topic name of the node as the views write it: not inside a longer name.
_NODE_TOPIC = re.compile(r'(?<![\w/])/mount_analysis/')


def namespaced(text: str, namespace: str) -> str:
    """
    Return a view's text with the node's topic names moved under ``namespace``.

    Parameters
    ----------
    text : str
        The RViz config or Foxglove layout text.
    namespace : str
        The namespace, with or without slashes (``left``, ``/robot/left``); empty: unchanged.

    Returns
    -------
    str
        The text with ``/mount_analysis/`` topic names prefixed by the namespace.

    """
    namespace = namespace.strip('/')
    if not namespace:
        return text
    return _NODE_TOPIC.sub(f'/{namespace}{NODE_TOPIC_PREFIX}', text)


def write_view(source: Path, target: Path, namespace: str) -> Path:
    """
    Write the view ``source`` to ``target`` for ``namespace``; return ``target``.

    Raises
    ------
    OSError
        When the source cannot be read or the target cannot be written.

    """
    target = Path(target).expanduser()
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(namespaced(Path(source).read_text(encoding='utf-8'), namespace),
                      encoding='utf-8')
    return target
