"""Display of scenes, observations and plans: matplotlib maps and meshcat 3D views.

``lognav.viz`` depends on the core library; the core never imports it.
"""

from .browser import (
    ChromiumNotFoundError,
    find_chromium,
    image_stats,
    is_blank,
    screenshot_html,
    screenshot_url,
)
from .memory_views import (
    field_point_cloud_html,
    plot_graph,
    plot_occupancy,
    plot_query,
    semantic_colors,
)
from .meshcat_view import SceneViewer, save_static_html, static_html
from .tables import plot_distance_ablation, plot_local_ablation, plot_real_table, plot_sim_table, plot_task_runs
from .topdown import (
    CATEGORY_COLORS,
    ROOM_COLORS,
    plot_observation,
    plot_topdown,
    save_figure,
)

__all__ = [
    "plot_distance_ablation",
    "plot_local_ablation",
    "plot_real_table",
    "plot_sim_table",
    "plot_task_runs",
    "CATEGORY_COLORS", "ROOM_COLORS", "ChromiumNotFoundError", "SceneViewer", "field_point_cloud_html",
    "find_chromium", "image_stats", "is_blank", "plot_graph", "plot_observation", "plot_occupancy", "plot_query",
    "plot_topdown", "save_figure", "save_static_html", "screenshot_html", "screenshot_url", "semantic_colors", "static_html",
]
