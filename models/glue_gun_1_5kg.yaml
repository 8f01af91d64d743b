# A process tool on the flange, as RAPID's tooldata (docs/method.md §6.1):
# the TCP frame from the flange (tool0) frame, the tool's mass and its centre
# of mass. Each number keeps its unit in its field's name; irb_drake converts
# to SI once, on loading (formats/tool_file.py).
#
# ASSUMPTIONS (no datasheet of a particular gun): a pneumatic bead-dispensing
# glue gun of 1.5 kg with its bracket and hose fitting, and a straight 150 mm
# nozzle along the flange's axis -- the figures the project's six-axis cell
# was specified with. The centre of mass 60 mm out along the flange axis puts
# the gun's body near the flange and the light nozzle beyond it.
name: glue_gun_1_5kg
tcp_mm: [0.0, 0.0, 150.0]     # the nozzle tip in the flange frame (z out of the flange)
rpy_deg: [0.0, 0.0, 0.0]      # the TCP frame's roll-pitch-yaw from the flange frame
mass_kg: 1.5
com_mm: [0.0, 0.0, 60.0]      # in the flange frame
