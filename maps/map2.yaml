format: tsrrlca-map/1
name: map2
description: >
  Map 2 (20.0 x 15.0 m): a larger office building, unseen in training. A 1.6 m wide corridor
  runs the full 20 m east-west; a 2.0 m wide spine corridor leaves it southwards at a
  T-junction (x 9.0-11.0, y 10.0-11.6). Four offices line the north side; a library, a
  workshop reached only through the library, a storage room, and a 9 x 10 m hall with
  columns fill the south.
size: [20.0, 15.0]          # width (x), height (y) in metres; origin at the lower-left corner

walls:
  - [[0.0, 0.0], [20.0, 0.0], [20.0, 15.0], [0.0, 15.0], [0.0, 0.0]]   # outer boundary
  # north side of the east-west corridor (y = 11.6)
  - [0.0, 11.6, 2.0, 11.6]
  - [2.9, 11.6, 6.5, 11.6]
  - [7.4, 11.6, 13.0, 11.6]
  - [14.0, 11.6, 17.5, 11.6]
  - [18.4, 11.6, 20.0, 11.6]
  # walls between the north offices
  - [5.0, 11.6, 5.0, 15.0]
  - [10.0, 11.6, 10.0, 15.0]
  - [16.0, 11.6, 16.0, 13.0]
  - [16.0, 13.8, 16.0, 15.0]
  # south side of the east-west corridor (y = 10.0)
  - [0.0, 10.0, 4.0, 10.0]
  - [5.0, 10.0, 9.0, 10.0]
  - [11.0, 10.0, 16.0, 10.0]
  - [16.9, 10.0, 20.0, 10.0]
  # west side of the spine (x = 9.0)
  - [9.0, 0.0, 9.0, 1.4]
  - [9.0, 2.3, 9.0, 7.5]
  - [9.0, 8.4, 9.0, 10.0]
  # east side of the spine (x = 11.0)
  - [11.0, 0.0, 11.0, 6.0]
  - [11.0, 7.0, 11.0, 10.0]
  # library / workshop (y = 5.0); the storage room in the workshop's south-east (x 6-9, y 0-3)
  - [0.0, 5.0, 1.2, 5.0]
  - [2.1, 5.0, 9.0, 5.0]
  - [[6.0, 0.0], [6.0, 3.0], [9.0, 3.0]]

doors:
  - {name: office_nw_door,    jambs: [[2.0, 11.6], [2.9, 11.6]]}   # office_nw - west_corridor
  - {name: office_n_door,     jambs: [[6.5, 11.6], [7.4, 11.6]]}   # office_n - west_corridor
  - {name: meeting_door,      jambs: [[13.0, 11.6], [14.0, 11.6]]} # meeting_room - east_corridor
  - {name: office_ne_door,    jambs: [[17.5, 11.6], [18.4, 11.6]]} # office_ne - east_corridor
  - {name: meeting_side_door, jambs: [[16.0, 13.0], [16.0, 13.8]]} # meeting_room - office_ne
  - {name: library_door,      jambs: [[4.0, 10.0], [5.0, 10.0]]}   # library - west_corridor
  - {name: library_side_door, jambs: [[9.0, 7.5], [9.0, 8.4]]}     # library - spine
  - {name: workshop_door,     jambs: [[1.2, 5.0], [2.1, 5.0]]}     # workshop - library
  - {name: storage_door,      jambs: [[9.0, 1.4], [9.0, 2.3]]}     # storage - spine
  - {name: hall_door,         jambs: [[11.0, 6.0], [11.0, 7.0]]}   # hall - spine
  - {name: hall_north_door,   jambs: [[16.0, 10.0], [16.9, 10.0]]} # hall - east_corridor

obstacles:
  - {name: office_nw_desk,    rect: [1.0, 13.0, 2.6, 13.8]}
  - {name: office_n_desk,     rect: [7.0, 13.2, 8.6, 14.0]}
  - {name: meeting_table,     rect: [11.5, 12.8, 14.5, 13.8]}
  - {name: office_ne_cabinet, rect: [19.4, 13.6, 20.0, 15.0]}     # north-east corner
  - {name: library_shelf_1,   rect: [2.0, 7.0, 5.0, 7.5]}
  - {name: library_shelf_2,   rect: [2.0, 8.5, 5.0, 9.0]}
  - {name: reading_table,     rect: [6.3, 6.0, 7.5, 7.2]}
  - {name: workbench,         rect: [2.0, 1.5, 4.0, 2.5]}
  - {name: workshop_cabinet,  rect: [7.6, 4.4, 9.0, 5.0]}         # north-east corner
  - {name: storage_cabinet,   rect: [6.0, 2.4, 6.6, 3.0]}         # north-west corner
  - {name: storage_shelf,     rect: [7.4, 0.0, 9.0, 0.6]}         # south-east corner
  # round columns, as octagons 0.48 m across
  - name: hall_column_sw
    polygon: [[13.9, 2.76], [14.1, 2.76], [14.24, 2.9], [14.24, 3.1],
              [14.1, 3.24], [13.9, 3.24], [13.76, 3.1], [13.76, 2.9]]
  - name: hall_column_se
    polygon: [[16.9, 2.76], [17.1, 2.76], [17.24, 2.9], [17.24, 3.1],
              [17.1, 3.24], [16.9, 3.24], [16.76, 3.1], [16.76, 2.9]]
  - name: hall_column_nw
    polygon: [[13.9, 6.76], [14.1, 6.76], [14.24, 6.9], [14.24, 7.1],
              [14.1, 7.24], [13.9, 7.24], [13.76, 7.1], [13.76, 6.9]]
  - name: hall_column_ne
    polygon: [[16.9, 6.76], [17.1, 6.76], [17.24, 6.9], [17.24, 7.1],
              [17.1, 7.24], [16.9, 7.24], [16.76, 7.1], [16.76, 6.9]]
  - {name: hall_sofa,         rect: [18.0, 0.0, 20.0, 0.8]}       # south-east corner

regions:
  - {name: office_nw,     label: room,         rect: [0.0, 11.6, 5.0, 15.0]}
  - {name: office_n,      label: room,         rect: [5.0, 11.6, 10.0, 15.0]}
  - {name: meeting_room,  label: room,         rect: [10.0, 11.6, 16.0, 15.0]}
  - {name: office_ne,     label: room,         rect: [16.0, 11.6, 20.0, 15.0]}
  - {name: library,       label: room,         rect: [0.0, 5.0, 9.0, 10.0]}
  - name: workshop        # L-shaped: wraps around the storage room
    label: room
    polygon: [[0.0, 0.0], [6.0, 0.0], [6.0, 3.0], [9.0, 3.0], [9.0, 5.0], [0.0, 5.0]]
  - {name: storage,       label: room,         rect: [6.0, 0.0, 9.0, 3.0]}
  - {name: hall,          label: room,         rect: [11.0, 0.0, 20.0, 10.0]}
  - {name: west_corridor, label: corridor,     rect: [0.0, 10.0, 9.0, 11.6]}
  - {name: east_corridor, label: corridor,     rect: [11.0, 10.0, 20.0, 11.6]}
  - {name: spine,         label: corridor,     rect: [9.0, 0.0, 11.0, 10.0]}
  - {name: junction,      label: intersection, rect: [9.0, 10.0, 11.0, 11.6]}

goals:
  office_nw:          [3.5, 14.2]
  office_n:           [6.0, 13.0]
  meeting_room:       [15.0, 14.3]
  office_ne:          [18.0, 13.0]
  library:            [7.5, 9.0]
  workshop:           [4.8, 3.8]
  storage:            [7.6, 1.7]
  hall:               [15.5, 5.0]
  hall_corner:        [19.0, 9.0]
  west_corridor_end:  [0.8, 10.8]
  east_corridor_end:  [19.2, 10.8]
  spine_end:          [10.0, 0.8]
  junction:           [10.0, 10.8]

# Start poses: name: [x, y, theta], metres and DEGREES (counter-clockwise from +x).
starts:
  west_corridor:  [0.8, 10.8, 0.0]
  workshop:       [1.0, 4.0, -90.0]
  spine:          [10.0, 1.8, 90.0]
  hall:           [19.0, 1.8, 180.0]
  meeting_room:   [11.0, 14.4, 0.0]
