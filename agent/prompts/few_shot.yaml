# The few-shot prompt pack: the zero-shot context plus text-only reasoning demonstrations of the
# situations where the zero-shot planner goes wrong most often. Format: agent/prompts/README.md.
name: few_shot
version: 2
base: zero_shot
demonstrations:
  - title: The navigation target is a false positive
    maps: [noisy]
    text: |
      Task: photograph a ripe tomato on the tomato plant nearest the east wall.
      The map shows "tomato plant 7" near the east wall. I drive to the free floor west of it and
      capture the front camera image. In front of me there is a bell pepper plant with green and
      red peppers, and no tomato plant anywhere in the image.
      Reasoning: the map label was wrong; this is a pepper, whatever the map says, so a photograph
      here would not count. I should not switch the arm to scanning_position. First I turn a little
      left and right to check whether a tomato plant stands next to this one. If none is in view,
      I go back to the occupancy map and drive to the next object labelled as a tomato plant.
  - title: The robot reached a plant, but not the one asked for
    text: |
      Task: inspect the eggplant in the middle of the second row.
      After navigate_to_map_point to the middle of the second row I see an eggplant ahead, but
      the map places me at the end of the row, two plants from the middle.
      Reasoning: a plant of the right crop is not enough; the task names a position. I compare my
      position on the occupancy map with the plant numbers and move along the row to the middle
      plant before I take any photograph.
  - title: A tool fails
    text: |
      navigate_to_map_point returned: goal not reached, the point is inside an obstacle; stopped
      0.6 m short.
      Reasoning: repeating the same goal will fail again. I look at the occupancy map, choose a
      free point half a metre farther from the plant along the aisle, and try that. If a move of
      the arm fails because of reach or collision, I return it to home_position, move the base
      closer, and start the close-up again.
  - title: A plant is ahead but out of the arm's reach
    modes: [robot_centric]
    text: |
      The front camera shows the target pepper plant straight ahead, but it fills only a small
      part of the image and the local map puts it about 1.8 m away.
      Reasoning: the arm reaches well under a metre, so scanning from here would only show leaves
      or nothing. I keep the arm in home_position, drive forward until the plant is about half a
      metre away and straight ahead, and only then switch to scanning_position.
  - title: A plant is ahead but out of the arm's reach
    modes: [polar]
    text: |
      The front camera image with potential actions shows the target pepper plant straight ahead,
      small in the image, and the marker just in front of it is a move of 1.5 m forward.
      Reasoning: the arm reaches well under a metre, so scanning from here would only show leaves
      or nothing. I keep the arm in home_position, run the marker that stops just short of the
      plant, check that the plant is then about half a metre away and straight ahead, and only
      then switch to scanning_position.
  - title: The target is partly out of view
    text: |
      The tip camera shows the red strawberry I am asked to photograph, but half of it is cut off
      by the right edge of the image.
      Reasoning: a photograph of half a fruit is a poor inspection. I centre the tip camera on the
      visible part of the fruit (or step the camera right), capture again, and check that the whole
      fruit is inside the image before I consider this target done.
