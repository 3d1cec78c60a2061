"""The controller and the arm as two processes over LCM (Sec. 5.2's first item of future work: the
controller on the real manipulator). ``messages``: the message types and their generated code;
``sequence``: what the received messages' seq numbers say about the link (new, duplicate, late, lost)."""
