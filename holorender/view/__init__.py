"""The interactive viewer: its model (:mod:`.viewer`: a scene built once, views that move
and refine), its one loop (:mod:`.session`: requests in, frames out), ``holorender view``'s
web server and page (:mod:`.server`) and the notebook widget (:mod:`.widget`, ``hr.show``),
which share the page's camera and input code (``controls.js``)."""
