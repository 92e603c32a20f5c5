"""Pictures of a plan: the predicted camera image (:mod:`~viewplan.render.predicted`),
the workcell from outside (:mod:`~viewplan.render.scene_view`), the search convergence
(:mod:`~viewplan.render.convergence`), and the all-or-nothing output writer
(:mod:`~viewplan.render.outputs`)."""
