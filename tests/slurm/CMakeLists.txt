# tools/slurm/submit.sh on a one-node Slurm of the test's own (label slurm): munged, slurmctld
# and slurmd from Debian's slurm-wlm and munge, 2 shards of the three 32 x 32 scenes of
# tests/browser/scenes/calibration and their merge against an unsharded run (~25 s, most of it
# the daemons starting and the node registering).
add_test(NAME cl_slurm_submit
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_slurm_test.sh $<TARGET_FILE:crosslight>
                 ${PROJECT_SOURCE_DIR})
# 77: slurm-wlm or munge is not installed. 90 s: the brief's bound; every wait inside is shorter.
set_tests_properties(cl_slurm_submit PROPERTIES LABELS slurm SKIP_RETURN_CODE 77 TIMEOUT 90)
