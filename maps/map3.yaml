format: tsrrlca-map/1
name: map3
description: >
  Map 3 (8.0 x 8.0 m): a small flat like the real robot's environment. A 1.5 m wide hallway
  runs north from the living room; the bathroom, the bedroom and the study open onto it, and
  the kitchen opens onto the living room. No corridor intersection.
size: [8.0, 8.0]            # width (x), height (y) in metres; origin at the lower-left corner

walls:
  - [[0.0, 0.0], [8.0, 0.0], [8.0, 8.0], [0.0, 8.0], [0.0, 0.0]]   # outer boundary
  # north wall of the living room (y = 3.0)
  - [0.0, 3.0, 3.6, 3.0]
  - [4.5, 3.0, 6.0, 3.0]
  - [6.9, 3.0, 8.0, 3.0]
  # west side of the hallway (x = 3.3)
  - [3.3, 3.0, 3.3, 3.8]
  - [3.3, 4.6, 3.3, 6.4]
  - [3.3, 7.3, 3.3, 8.0]
  # east side of the hallway (x = 4.8)
  - [4.8, 3.0, 4.8, 6.0]
  - [4.8, 6.9, 4.8, 8.0]
  # bathroom / bedroom (y = 5.3) and kitchen / study (y = 5.0)
  - [0.0, 5.3, 3.3, 5.3]
  - [4.8, 5.0, 8.0, 5.0]

doors:
  - {name: hallway_door,  jambs: [[3.6, 3.0], [4.5, 3.0]]}   # hallway - living_room
  - {name: kitchen_door,  jambs: [[6.0, 3.0], [6.9, 3.0]]}   # kitchen - living_room
  - {name: bathroom_door, jambs: [[3.3, 3.8], [3.3, 4.6]]}   # bathroom - hallway
  - {name: bedroom_door,  jambs: [[3.3, 6.4], [3.3, 7.3]]}   # bedroom - hallway
  - {name: study_door,    jambs: [[4.8, 6.0], [4.8, 6.9]]}   # study - hallway

obstacles:
  - {name: sofa,          rect: [1.0, 0.0, 3.0, 0.8]}        # against the south wall
  - {name: coffee_table,  rect: [1.5, 1.6, 2.5, 2.1]}
  - {name: dining_table,  rect: [5.2, 1.0, 6.6, 1.9]}
  - {name: bathtub,       rect: [0.0, 3.0, 1.6, 3.8]}        # south-west corner
  - {name: bed,           rect: [0.0, 6.2, 1.5, 8.0]}        # north-west corner
  - {name: study_desk,    rect: [7.2, 5.8, 8.0, 7.2]}        # against the east wall
  - {name: kitchen_counter, rect: [7.4, 3.0, 8.0, 5.0]}      # along the east wall

regions:
  - {name: living_room, label: room,     rect: [0.0, 0.0, 8.0, 3.0]}
  - {name: bathroom,    label: room,     rect: [0.0, 3.0, 3.3, 5.3]}
  - {name: bedroom,     label: room,     rect: [0.0, 5.3, 3.3, 8.0]}
  - {name: kitchen,     label: room,     rect: [4.8, 3.0, 8.0, 5.0]}
  - {name: study,       label: room,     rect: [4.8, 5.0, 8.0, 8.0]}
  - {name: hallway,     label: corridor, rect: [3.3, 3.0, 4.8, 8.0]}

goals:
  living_room:  [4.0, 1.5]
  sofa:         [2.0, 1.2]
  bathroom:     [2.3, 4.6]
  bedroom:      [2.4, 6.8]
  kitchen:      [5.8, 4.2]
  study:        [6.0, 7.2]
  hallway_end:  [4.05, 7.5]

# Start poses: name: [x, y, theta], metres and DEGREES (counter-clockwise from +x).
starts:
  hallway:      [4.05, 7.4, -90.0]
  living_room:  [0.7, 2.3, 0.0]
  study:        [5.6, 5.6, 90.0]
