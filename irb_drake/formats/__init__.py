"""Every file a user reads or writes, one module per file format: its schema,
its one reader and one writer, its units. Everything past a reader is SI
(docs/method.md §1); degrees and millimetres stay here.

* ``task_file``: a task (the shipped tasks and the user's own);
* ``result_file``: a plan's result.yaml;
* ``robot_file``: the robot data (and the identified friction written into it);
* ``settings_files``: the execution, Monte Carlo and friction-study settings;
* ``tool_file``: a process tool on the flange (RAPID's tooldata);
* ``units``: millimetres and poses as the files spell them, to SI.
"""
