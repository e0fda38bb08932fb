"""The Evaluation tab (for an engineer choosing N_D and P_FA): P_D, delays, false alarms and the ROC over
an ``drilldiag evaluate`` result folder or a ``drilldiag batch`` output folder — many logs, not one."""
