format: tsrrlca-map/1
name: val2
description: >
  Validation map 2 (16.0 x 14.0 m): an open-plan office, used to choose designs (Maps 2 and 3
  are kept for the final figures). An L-shaped 80 m^2 open hall with four desk islands, two
  columns and a printer fills the south-west; a quiet room sits in its south-west corner, and a
  meeting room and an office open off its east side. A 1.8 m wide corridor leaves the hall
  northwards through a double door and ends at the north wall; off it lie the archive (with a
  storage room reached only through the archive) and a workshop. Doors are 0.75-1.2 m wide.
  No corridor intersection.
size: [16.0, 14.0]          # width (x), height (y) in metres; origin at the lower-left corner

# Walls are segments [x1, y1, x2, y2] or polylines [[x, y], ...]. Doors are gaps: a wall stops at
# each jamb of a door.
walls:
  - [[0.0, 0.0], [16.0, 0.0], [16.0, 14.0], [0.0, 14.0], [0.0, 0.0]]   # outer boundary
  # the quiet room in the hall's south-west corner (x 0-3, y 0-3), its door in the north wall
  - [0.0, 3.0, 1.1, 3.0]
  - [[1.85, 3.0], [3.0, 3.0], [3.0, 0.0]]
  # the hall's east wall (x = 10.5) and the wall between meeting room and office (y = 4.5)
  - [10.5, 0.0, 10.5, 3.0]
  - [10.5, 4.1, 10.5, 6.8]
  - [10.5, 7.6, 10.5, 8.5]
  - [10.5, 4.5, 16.0, 4.5]
  # the hall's and the office's north wall (y = 8.5), the corridor's double door
  - [0.0, 8.5, 6.4, 8.5]
  - [7.6, 8.5, 16.0, 8.5]
  # west side of the corridor (x = 6.0)
  - [6.0, 8.5, 6.0, 9.6]
  - [6.0, 10.5, 6.0, 14.0]
  # east side of the corridor (x = 7.8)
  - [7.8, 8.5, 7.8, 11.0]
  - [7.8, 12.0, 7.8, 14.0]
  # archive / storage (y = 11.5)
  - [0.0, 11.5, 1.5, 11.5]
  - [2.25, 11.5, 6.0, 11.5]

# A door is the gap between two jambs. Its in-door region is made from the jambs: the opening,
# reaching `reach` m (default 0.4) into the spaces on both sides.
doors:
  - {name: quiet_door,     jambs: [[1.1, 3.0], [1.85, 3.0]]}    # quiet_room - hall (0.75 m)
  - {name: meeting_door,   jambs: [[10.5, 3.0], [10.5, 4.1]]}   # meeting_room - hall (1.1 m)
  - {name: office_door,    jambs: [[10.5, 6.8], [10.5, 7.6]]}   # office - hall (0.8 m)
  - {name: corridor_door,  jambs: [[6.4, 8.5], [7.6, 8.5]]}     # corridor - hall (1.2 m)
  - {name: archive_door,   jambs: [[6.0, 9.6], [6.0, 10.5]]}    # archive - corridor (0.9 m)
  - {name: storage_door,   jambs: [[1.5, 11.5], [2.25, 11.5]]}  # storage - archive (0.75 m)
  - {name: workshop_door,  jambs: [[7.8, 11.0], [7.8, 12.0]]}   # workshop - corridor (1.0 m)

# Obstacles: rect [x_min, y_min, x_max, y_max] or polygon [[x, y], ...]. Free-standing ones keep
# at least 0.8 m from walls and from each other; the others stand against a wall.
obstacles:
  # the hall: four desk islands, two round columns (octagons 0.48 m across), a printer
  - {name: desks_sw,        rect: [4.2, 1.0, 6.4, 2.2]}
  - {name: desks_se,        rect: [7.4, 1.0, 9.6, 2.2]}
  - {name: desks_nw,        rect: [1.0, 5.0, 3.2, 6.2]}
  - {name: desks_ne,        rect: [7.4, 4.8, 9.6, 6.0]}
  - name: hall_column_s
    polygon: [[5.15, 3.76], [5.35, 3.76], [5.49, 3.9], [5.49, 4.1],
              [5.35, 4.24], [5.15, 4.24], [5.01, 4.1], [5.01, 3.9]]
  - name: hall_column_n
    polygon: [[5.15, 6.76], [5.35, 6.76], [5.49, 6.9], [5.49, 7.1],
              [5.35, 7.24], [5.15, 7.24], [5.01, 7.1], [5.01, 6.9]]
  - {name: printer,         rect: [0.0, 7.7, 1.2, 8.5]}         # north-west corner
  - {name: armchair,        rect: [0.0, 0.0, 0.8, 0.8]}         # the quiet room's corner
  - {name: meeting_table,   rect: [12.0, 1.2, 14.6, 2.6]}
  - {name: office_desk,     rect: [15.2, 5.5, 16.0, 7.3]}       # against the east wall
  - {name: office_shelf,    rect: [11.5, 4.5, 13.5, 4.9]}       # against the south wall
  - {name: archive_shelf,   rect: [1.0, 9.3, 4.5, 9.7]}
  - {name: archive_cabinet, rect: [4.6, 11.0, 6.0, 11.5]}       # north-east corner
  - {name: storage_shelf_n, rect: [0.0, 13.4, 3.0, 14.0]}       # north-west corner
  - {name: storage_shelf_e, rect: [5.4, 12.3, 6.0, 14.0]}       # north-east corner
  - {name: workbench_w,     rect: [9.0, 10.0, 11.5, 11.0]}
  - {name: workbench_e,     rect: [12.5, 10.0, 15.0, 11.0]}
  - {name: tool_cabinet,    rect: [9.0, 13.4, 11.0, 14.0]}      # against the north wall
  - {name: workshop_column, rect: [12.0, 12.3, 12.4, 12.7]}

# Place regions: label room, corridor, intersection (or door). Together with the doors' in-door
# regions they cover the whole free space without overlapping.
regions:
  - name: hall            # L-shaped: wraps around the quiet room
    label: room
    polygon: [[3.0, 0.0], [10.5, 0.0], [10.5, 8.5], [0.0, 8.5], [0.0, 3.0], [3.0, 3.0]]
  - {name: quiet_room,    label: room,     rect: [0.0, 0.0, 3.0, 3.0]}
  - {name: meeting_room,  label: room,     rect: [10.5, 0.0, 16.0, 4.5]}
  - {name: office,        label: room,     rect: [10.5, 4.5, 16.0, 8.5]}
  - {name: corridor,      label: corridor, rect: [6.0, 8.5, 7.8, 14.0]}
  - {name: archive,       label: room,     rect: [0.0, 8.5, 6.0, 11.5]}
  - {name: storage,       label: room,     rect: [0.0, 11.5, 6.0, 14.0]}
  - {name: workshop,      label: room,     rect: [7.8, 8.5, 16.0, 14.0]}

# Goals: name: [x, y] in metres, each at least 0.6 m from every wall.
goals:
  hall:           [5.25, 5.6]
  printer:        [1.9, 7.5]
  quiet_room:     [1.9, 1.4]
  meeting_room:   [13.3, 3.5]
  office:         [13.0, 6.5]
  corridor:       [6.9, 9.8]
  corridor_end:   [6.9, 13.3]
  archive:        [3.0, 10.6]
  storage:        [3.0, 12.4]
  workshop:       [14.5, 12.5]

# Start poses: name: [x, y, theta], metres and DEGREES (counter-clockwise from +x); one per
# region they are named after.
starts:
  hall:           [8.5, 3.5, 180.0]
  quiet_room:     [2.3, 1.0, 90.0]
  meeting_room:   [15.0, 0.8, 90.0]
  corridor:       [6.9, 13.0, -90.0]
  storage:        [1.0, 12.4, 0.0]
  workshop:       [9.0, 12.5, 0.0]
