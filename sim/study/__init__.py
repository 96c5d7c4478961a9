"""The paper's online user study as a tool: a web server, bot participants, export, analysis.

``navexplain study serve`` runs a protocol (``protocol.py``: a TOML file, ``paper-study``
by default) as a Starlette application on uvicorn (``app.py``: routes and pages;
``flow.py``: the steps and which one is current; ``elicitation.py``: the drop-downs and
their examples; ``forms.py``: checking what is posted; ``navexplain.sim.picture`` draws the map in
the GIF's colours; ``gif_jobs.py``: the final run, rendered in a worker process). Every page
shown and every answer go into one SQLite file (``database.py``). Each map instance is the
chat's own ``Session`` (``dialogue.py``), rebuilt from the stored replies after a restart.
``study simulate`` drives the same forms with seeded bot participants (``bots.py``),
``study export`` writes the CSV and Table I (``export.py``) and ``study analyze`` runs the
paper's tests on it (``analysis.py``).

Needs the ``study`` extra: ``pip install 'navexplain[study]'``.
"""
