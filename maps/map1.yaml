format: tsrrlca-map/1
name: map1
description: >
  Map 1, the training map (15.0 x 9.0 m): an office floor. A 2.0 m wide east-west corridor
  crosses a 1.8 m wide north-south corridor at x 9.0-10.8, y 3.5-5.5. Six rooms open onto the
  corridors; the two north-west offices are also joined by a door of their own.
size: [15.0, 9.0]           # width (x), height (y) in metres; origin at the lower-left corner

# Walls are segments [x1, y1, x2, y2] or polylines [[x, y], ...]. Doors are gaps: a wall stops at
# each jamb of a door.
walls:
  - [[0.0, 0.0], [15.0, 0.0], [15.0, 9.0], [0.0, 9.0], [0.0, 0.0]]   # outer boundary
  # north side of the east-west corridor (y = 5.5)
  - [0.0, 5.5, 2.0, 5.5]
  - [2.9, 5.5, 9.0, 5.5]
  - [10.8, 5.5, 15.0, 5.5]
  # south side of the east-west corridor (y = 3.5)
  - [0.0, 3.5, 3.0, 3.5]
  - [3.9, 3.5, 9.0, 3.5]
  - [10.8, 3.5, 12.4, 3.5]
  - [13.3, 3.5, 15.0, 3.5]
  # west side of the north-south corridor (x = 9.0)
  - [9.0, 0.0, 9.0, 1.2]
  - [9.0, 2.1, 9.0, 3.5]
  - [9.0, 5.5, 9.0, 7.0]
  - [9.0, 7.9, 9.0, 9.0]
  # east side of the north-south corridor (x = 10.8)
  - [10.8, 0.0, 10.8, 3.5]
  - [10.8, 5.5, 10.8, 6.6]
  - [10.8, 7.6, 10.8, 9.0]
  # between the two north-west offices (x = 4.5) and between lab and kitchen (x = 6.0)
  - [4.5, 5.5, 4.5, 7.4]
  - [4.5, 8.2, 4.5, 9.0]
  - [6.0, 0.0, 6.0, 3.5]

# A door is the gap between two jambs. Its in-door region is made from the jambs: the opening,
# reaching `reach` m (default 0.4) into the spaces on both sides.
doors:
  - {name: office_1_door,   jambs: [[2.0, 5.5], [2.9, 5.5]]}     # office_1 - west_corridor
  - {name: offices_door,    jambs: [[4.5, 7.4], [4.5, 8.2]]}     # office_1 - office_2
  - {name: office_2_door,   jambs: [[9.0, 7.0], [9.0, 7.9]]}     # office_2 - north_corridor
  - {name: meeting_door,    jambs: [[10.8, 6.6], [10.8, 7.6]]}   # meeting_room - north_corridor
  - {name: lab_door,        jambs: [[3.0, 3.5], [3.9, 3.5]]}     # lab - west_corridor
  - {name: kitchen_door,    jambs: [[9.0, 1.2], [9.0, 2.1]]}     # kitchen - south_corridor
  - {name: lounge_door,     jambs: [[12.4, 3.5], [13.3, 3.5]]}   # lounge - east_corridor

# Obstacles: rect [x_min, y_min, x_max, y_max] or polygon [[x, y], ...]. Free-standing ones keep
# at least 0.8 m from walls and from each other; the others stand against a wall.
obstacles:
  - {name: office_1_desk,   rect: [1.0, 7.2, 2.6, 8.0]}
  - {name: office_2_desk,   rect: [6.2, 6.4, 7.6, 7.2]}
  - {name: office_2_cabinet, rect: [5.5, 8.5, 6.7, 9.0]}          # against the north wall
  - {name: meeting_table,   rect: [12.0, 6.7, 14.0, 7.8]}
  - {name: lab_bench,       rect: [1.5, 1.0, 3.5, 1.8]}
  - {name: lab_cabinet,     rect: [5.4, 0.0, 6.0, 1.2]}           # in the south-east corner
  - {name: kitchen_table,   rect: [7.0, 1.2, 8.0, 2.2]}
  - {name: lounge_column,   rect: [12.7, 1.4, 13.1, 1.8]}
  - {name: lounge_sofa,     rect: [14.2, 0.8, 15.0, 2.6]}         # against the east wall

# Place regions: label room, corridor, intersection (or door). Together with the doors' in-door
# regions they cover the whole free space without overlapping.
regions:
  - {name: office_1,       label: room,         rect: [0.0, 5.5, 4.5, 9.0]}
  - {name: office_2,       label: room,         rect: [4.5, 5.5, 9.0, 9.0]}
  - {name: meeting_room,   label: room,         rect: [10.8, 5.5, 15.0, 9.0]}
  - {name: lab,            label: room,         rect: [0.0, 0.0, 6.0, 3.5]}
  - {name: kitchen,        label: room,         rect: [6.0, 0.0, 9.0, 3.5]}
  - {name: lounge,         label: room,         rect: [10.8, 0.0, 15.0, 3.5]}
  - {name: west_corridor,  label: corridor,     rect: [0.0, 3.5, 9.0, 5.5]}
  - {name: east_corridor,  label: corridor,     rect: [10.8, 3.5, 15.0, 5.5]}
  - {name: north_corridor, label: corridor,     rect: [9.0, 5.5, 10.8, 9.0]}
  - {name: south_corridor, label: corridor,     rect: [9.0, 0.0, 10.8, 3.5]}
  - {name: crossing,       label: intersection, rect: [9.0, 3.5, 10.8, 5.5]}

# Goals: name: [x, y] in metres.
goals:
  office_1:            [3.3, 7.0]
  office_2:            [7.0, 8.0]
  meeting_room:        [13.0, 6.0]
  lab:                 [2.5, 2.6]
  kitchen:             [7.5, 0.6]
  lounge:              [12.0, 2.6]
  west_corridor_end:   [0.8, 4.5]
  east_corridor_end:   [14.2, 4.5]
  north_corridor_end:  [9.9, 8.4]
  south_corridor_end:  [9.9, 0.6]
  crossing:            [9.9, 4.5]

# Start poses: name: [x, y, theta], metres and DEGREES (counter-clockwise from +x).
starts:
  west_corridor:  [1.0, 4.5, 0.0]
  lab:            [1.0, 2.6, 0.0]
  meeting_room:   [14.2, 8.2, 180.0]
  crossing:       [9.9, 4.5, 90.0]
  lounge:         [11.6, 0.8, 90.0]
