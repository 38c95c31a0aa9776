"""What a command does, without argparse: scene files, sources and overrides
(:mod:`.scene`), stills, batches and figures (:mod:`.stills`, :mod:`.figure`), turntables
(:mod:`.turntable`), films of simulations (:mod:`.film`), the golden-image checks
(:mod:`.golden`) and the same work on a Dask cluster (:mod:`.cluster`)."""
