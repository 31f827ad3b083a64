"""
The ROS interface classes named by the node's tables (``pkg/msg/Name``, ``pkg/srv/Name``).

:mod:`mount_analysis.service_table` and :mod:`mount_analysis.topic_table` name the types as
text, so that they are readable without ROS; here they become the generated classes.
"""

from __future__ import annotations

import importlib
from typing import Any


def interface_class(name: str) -> Any:
    """
    Return the class of an interface type name.

    Parameters
    ----------
    name : str
        ``package/msg/Name`` or ``package/srv/Name``, e.g. ``std_srvs/srv/Trigger``.

    Returns
    -------
    type
        The generated message or service class.

    """
    package, kind, cls = name.split('/')
    return getattr(importlib.import_module(f'{package}.{kind}'), cls)
