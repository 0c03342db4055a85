"""GBC's built-in plugins (installed as the ``gbc_plugins`` package): one module per plugin.

They register through the same hooks a third-party package uses; the manager imports the modules
listed in BUILTIN_PLUGINS explicitly (no entry-point scan is needed for them).
"""

BUILTIN_PLUGINS: tuple[str, ...] = (
    "gbc_plugins.segmenters.whole",
    "gbc_plugins.segmenters.components",
    "gbc_plugins.segmenters.curvature",
    "gbc_plugins.segmenters.spectral",
    "gbc_plugins.primitives.obb",
    "gbc_plugins.primitives.superquadric",
    "gbc_plugins.selectors.largest",
    "gbc_plugins.selectors.baselines",
    "gbc_plugins.selectors.mlp",
    "gbc_plugins.selectors.ranker",
    "gbc_plugins.closure.sampling",
    "gbc_plugins.closure.prop1",
    "gbc_plugins.hands.none",
    "gbc_plugins.hands.models",
    "gbc_plugins.hands.rlg",
    "gbc_plugins.hands.approach",
    "gbc_plugins.check.none",
    "gbc_plugins.check.mujoco_check",
    "gbc_plugins.selectors.commands",
)
