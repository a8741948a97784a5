"""Studies that fly many flights into one table or report: the plants compared on one scenario
(``compare_plants``) and in open loop (``plant_response``, ``inner_loop_step``), the formation suite
(``suite``, over ``formation_set`` and ``formation_generator``), the conditions table (``conditions_table``), the
report of the paper's claims (``paper_report``) and the bench (``bench``).  Each is one ``formation`` command.
"""
