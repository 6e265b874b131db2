"""The names of the plot files a run writes (without matplotlib, which the plots' own modules
import: the output folder's checks need the names, not the plots)."""

#: File written by each plot of :func:`drake_qmpc.run.plots.write_plots`.
PLOT_FILES = {
    "x_y_yaw": "x_y_yaw.png",
    "position": "position.png",
    "attitude": "attitude.png",
    "xy_plane": "xy_plane.png",
    "solve_times": "solve_times.png",
    "contact_forces": "contact_forces.png",
    "gait": "gait.png",
    "velocity": "velocity.png",
    "tracking_error": "tracking_error.png",
    "terrain": "terrain.png",
}

#: File of the estimate-against-truth plot (:func:`drake_qmpc.run.plots.estimation.plot_estimation`).
ESTIMATION_PLOT = "estimation.png"
