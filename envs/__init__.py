"""Navigation environments of sb3-aux (imported as ``sb3_aux.envs``); no torch here."""
