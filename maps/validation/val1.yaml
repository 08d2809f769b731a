format: tsrrlca-map/1
name: val1
description: >
  Validation map 1 (22.0 x 12.0 m): a hotel floor, used to choose designs (Maps 2 and 3 are
  kept for the final figures). A 1.8 m wide double-loaded corridor runs east from the lobby
  (x 0-5, the full height of the floor, which the corridor enters without a door) and bends
  north at x 16.6-18.4: the bend is a plain corner, not a crossing. A 1.6 m wide side
  corridor leaves the east-west arm southwards at a T-junction (x 10.0-11.6, y 5.0-6.8) and
  ends at the south wall. Ten small guest rooms with a bed in a corner open onto the
  corridors on both sides; a breakfast room opens onto the corner.
size: [22.0, 12.0]          # width (x), height (y) in metres; origin at the lower-left corner

# Walls are segments [x1, y1, x2, y2] or polylines [[x, y], ...]. Doors are gaps: a wall stops at
# each jamb of a door.
walls:
  - [[0.0, 0.0], [22.0, 0.0], [22.0, 12.0], [0.0, 12.0], [0.0, 0.0]]   # outer boundary
  # the lobby's east wall (x = 5.0), open where the corridor enters (y 5.0-6.8)
  - [5.0, 0.0, 5.0, 5.0]
  - [5.0, 6.8, 5.0, 12.0]
  # north side of the east-west corridor (y = 6.8)
  - [5.0, 6.8, 6.0, 6.8]
  - [6.9, 6.8, 8.6, 6.8]
  - [9.5, 6.8, 12.2, 6.8]
  - [13.1, 6.8, 16.6, 6.8]
  # between the north rooms
  - [7.9, 6.8, 7.9, 12.0]
  - [10.8, 6.8, 10.8, 12.0]
  - [13.7, 6.8, 13.7, 12.0]
  # west side of the north corridor (x = 16.6), the corner room's door
  - [16.6, 6.8, 16.6, 9.5]
  - [16.6, 10.4, 16.6, 12.0]
  # south side of the east-west corridor and of the corner (y = 5.0), on to the east wall
  - [5.0, 5.0, 5.8, 5.0]
  - [6.7, 5.0, 8.4, 5.0]
  - [9.3, 5.0, 10.0, 5.0]
  - [11.6, 5.0, 12.6, 5.0]
  - [13.5, 5.0, 15.2, 5.0]
  - [16.1, 5.0, 17.0, 5.0]
  - [18.0, 5.0, 22.0, 5.0]
  # the side corridor (x 10.0-11.6) and the walls between the south rooms
  - [7.5, 0.0, 7.5, 5.0]
  - [10.0, 0.0, 10.0, 5.0]
  - [11.6, 0.0, 11.6, 5.0]
  - [14.1, 0.0, 14.1, 5.0]
  - [16.6, 0.0, 16.6, 5.0]
  # east side of the north corridor (x = 18.4) and between the two east rooms (y = 8.5)
  - [18.4, 5.0, 18.4, 7.2]
  - [18.4, 8.1, 18.4, 9.8]
  - [18.4, 10.7, 18.4, 12.0]
  - [18.4, 8.5, 22.0, 8.5]

# A door is the gap between two jambs. Its in-door region is made from the jambs: the opening,
# reaching `reach` m (default 0.4) into the spaces on both sides.
doors:
  - {name: room_01_door,   jambs: [[6.0, 6.8], [6.9, 6.8]]}     # room_01 - corridor_west
  - {name: room_02_door,   jambs: [[8.6, 6.8], [9.5, 6.8]]}     # room_02 - corridor_west
  - {name: room_03_door,   jambs: [[12.2, 6.8], [13.1, 6.8]]}   # room_03 - corridor_east
  - {name: room_04_door,   jambs: [[16.6, 9.5], [16.6, 10.4]]}  # room_04 - corridor_north
  - {name: room_05_door,   jambs: [[5.8, 5.0], [6.7, 5.0]]}     # room_05 - corridor_west
  - {name: room_06_door,   jambs: [[8.4, 5.0], [9.3, 5.0]]}     # room_06 - corridor_west
  - {name: room_07_door,   jambs: [[12.6, 5.0], [13.5, 5.0]]}   # room_07 - corridor_east
  - {name: room_08_door,   jambs: [[15.2, 5.0], [16.1, 5.0]]}   # room_08 - corridor_east
  - {name: breakfast_door, jambs: [[17.0, 5.0], [18.0, 5.0]]}   # breakfast_room - the corner
  - {name: room_09_door,   jambs: [[18.4, 7.2], [18.4, 8.1]]}   # room_09 - corridor_north
  - {name: room_10_door,   jambs: [[18.4, 9.8], [18.4, 10.7]]}  # room_10 - corridor_north

# Obstacles: rect [x_min, y_min, x_max, y_max] or polygon [[x, y], ...]. Free-standing ones keep
# at least 0.8 m from walls and from each other; the others stand against a wall. Each guest
# room's bed stands in the corner away from its door.
obstacles:
  - {name: reception_desk,  rect: [1.0, 11.3, 3.5, 12.0]}       # against the north wall
  - {name: lobby_sofa,      rect: [1.2, 2.0, 3.0, 2.8]}
  - {name: lobby_table,     rect: [1.6, 3.6, 2.6, 4.2]}
  - {name: lobby_column,    rect: [2.3, 6.6, 2.7, 7.0]}
  - {name: room_01_bed,     rect: [5.0, 10.0, 6.4, 12.0]}       # north-west corner
  - {name: room_02_bed,     rect: [9.4, 10.0, 10.8, 12.0]}      # north-east corner
  - {name: room_03_bed,     rect: [10.8, 10.0, 12.2, 12.0]}     # north-west corner
  - {name: room_04_bed,     rect: [13.7, 10.2, 15.1, 12.0]}     # north-west corner
  - {name: room_05_bed,     rect: [5.0, 0.0, 6.4, 2.0]}         # south-west corner
  - {name: room_06_bed,     rect: [8.6, 0.0, 10.0, 2.0]}        # south-east corner
  - {name: room_07_bed,     rect: [11.6, 0.0, 13.0, 2.0]}       # south-west corner
  - {name: room_08_bed,     rect: [15.2, 0.0, 16.6, 2.0]}       # south-east corner
  - {name: room_09_bed,     rect: [20.6, 6.5, 22.0, 8.5]}       # north-east corner
  - {name: room_10_bed,     rect: [20.6, 10.0, 22.0, 12.0]}     # north-east corner
  - {name: breakfast_table_1, rect: [18.0, 1.4, 19.0, 2.2]}
  - {name: breakfast_table_2, rect: [20.0, 1.4, 21.0, 2.2]}
  - {name: breakfast_table_3, rect: [18.0, 3.2, 19.0, 3.9]}
  - {name: buffet,          rect: [21.4, 3.2, 22.0, 5.0]}       # north-east corner

# Place regions: label room, corridor, intersection (or door). Together with the doors' in-door
# regions they cover the whole free space without overlapping. The corner of the L belongs to
# the north corridor; only the T-junction is an intersection.
regions:
  - {name: lobby,           label: room,         rect: [0.0, 0.0, 5.0, 12.0]}
  - {name: room_01,         label: room,         rect: [5.0, 6.8, 7.9, 12.0]}
  - {name: room_02,         label: room,         rect: [7.9, 6.8, 10.8, 12.0]}
  - {name: room_03,         label: room,         rect: [10.8, 6.8, 13.7, 12.0]}
  - {name: room_04,         label: room,         rect: [13.7, 6.8, 16.6, 12.0]}
  - {name: room_05,         label: room,         rect: [5.0, 0.0, 7.5, 5.0]}
  - {name: room_06,         label: room,         rect: [7.5, 0.0, 10.0, 5.0]}
  - {name: room_07,         label: room,         rect: [11.6, 0.0, 14.1, 5.0]}
  - {name: room_08,         label: room,         rect: [14.1, 0.0, 16.6, 5.0]}
  - {name: breakfast_room,  label: room,         rect: [16.6, 0.0, 22.0, 5.0]}
  - {name: room_09,         label: room,         rect: [18.4, 5.0, 22.0, 8.5]}
  - {name: room_10,         label: room,         rect: [18.4, 8.5, 22.0, 12.0]}
  - {name: corridor_west,   label: corridor,     rect: [5.0, 5.0, 10.0, 6.8]}
  - {name: corridor_east,   label: corridor,     rect: [11.6, 5.0, 16.6, 6.8]}
  - {name: corridor_north,  label: corridor,     rect: [16.6, 5.0, 18.4, 12.0]}   # with the corner
  - {name: side_corridor,   label: corridor,     rect: [10.0, 0.0, 11.6, 5.0]}
  - {name: junction,        label: intersection, rect: [10.0, 5.0, 11.6, 6.8]}

# Goals: name: [x, y] in metres, each at least 0.6 m from every wall.
goals:
  lobby:               [2.5, 9.0]
  room_02:             [8.7, 9.2]
  room_04:             [15.0, 8.0]
  room_06:             [8.2, 3.2]
  room_08:             [15.3, 3.0]
  room_10:             [20.0, 9.2]
  breakfast_room:      [20.0, 3.0]
  junction:            [10.8, 5.9]
  corner:              [17.5, 5.9]
  corridor_north_end:  [17.5, 11.3]
  side_corridor_end:   [10.8, 0.7]

# Start poses: name: [x, y, theta], metres and DEGREES (counter-clockwise from +x); one per
# region they are named after.
starts:
  lobby:           [1.0, 5.9, 0.0]
  corridor_east:   [14.0, 5.9, 180.0]
  room_03:         [12.0, 8.5, -90.0]
  room_07:         [13.3, 3.0, 90.0]
  room_09:         [19.5, 6.0, 90.0]
  breakfast_room:  [17.4, 0.8, 90.0]
  side_corridor:   [10.8, 2.2, 90.0]
