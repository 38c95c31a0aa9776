"""The interactive viewer: its model (:mod:`.viewer`: a scene built once, views that move
and refine) and ``holorender view``'s web server and page (:mod:`.server`)."""
