# Prompt template for LLM pattern synthesis (LGPF paper, section IV-C), in four parts plus the
# text completion. Edit freely: {shape} is the user's description, {boxes} the requested box count.
# The system message is task_definition + content_rules + unwanted_behaviours + the few-shot
# examples; the user message is the completion.
task_definition: >-
  You draw sketches out of small square boxes. I give you the name or description of a target
  shape. Lay boxes along the outline (or the strokes, for letters, digits and words) of that
  shape so that someone looking at the boxes recognises it, and answer with the position of
  every box.
content_rules: >-
  The drawing area is an image of 512 by 512 pixels. Every box is 20 by 20 pixels. The origin
  (0, 0) is the top-left corner of the image, x grows to the right and y grows downwards. Give
  each box as [x of its centre, y of its centre] with whole numbers between 10 and 502. Boxes
  must not overlap: keep centres at least 20 pixels apart. Use most of the image: the shape
  should be large and centred.
unwanted_behaviours: >-
  Do not add lines, curves, fills, shading, frames or decorations that are not part of the target
  shape. Do not fill the inside of closed shapes: boxes go on the outline only. Do not draw
  several copies of the shape. Do not explain, apologise or add any text: reply only with the
  list of coordinates in the format [[x1, y1], [x2, y2], ...].
few_shot_intro: "Examples of what to do:"
example_format: "Target shape: {shape}\nNumber of boxes: {boxes}\nOutput: {output}"
completion: "Target shape: {shape}\nOutput:"
completion_with_boxes: "Target shape: {shape}\nNumber of boxes: {boxes}\nOutput:"
# A second attempt after an unusable reply: {error} says what was wrong with it.
retry: >-
  Your answer could not be used: {error}. Answer again for the target shape "{shape}" with only
  the list of box centres [[x1, y1], [x2, y2], ...], at least 3 boxes, all inside the 512x512 image.
examples:
  - shape: A circle
    boxes: 12
    output: [[56, 256], [83, 156], [156, 83], [256, 56], [356, 83], [429, 156], [456, 256], [429, 356], [356, 429], [256, 456], [156, 429], [83, 356]]
  - shape: A triangle
    boxes: 12
    output: [[83, 356], [169, 356], [126, 281], [169, 206], [213, 131], [299, 131], [256, 56], [343, 206], [386, 281], [343, 356], [429, 356], [256, 356]]
  - shape: A square
    boxes: 16
    output: [[56, 56], [56, 156], [56, 256], [56, 356], [56, 456], [156, 456], [256, 456], [356, 456], [456, 456], [456, 356], [456, 256], [456, 156], [456, 56], [356, 56], [256, 56], [156, 56]]
  - shape: A rectangle
    boxes: 14
    output: [[256, 376], [156, 376], [56, 376], [56, 296], [56, 216], [56, 136], [136, 136], [216, 136], [296, 136], [376, 136], [456, 136], [456, 256], [456, 376], [356, 376]]
  - shape: A horizontal line
    boxes: 8
    output: [[56, 256], [113, 256], [170, 256], [227, 256], [285, 256], [342, 256], [399, 256], [456, 256]]
  - shape: A plus sign
    boxes: 13
    output: [[56, 256], [123, 256], [189, 256], [256, 256], [256, 189], [256, 122], [256, 56], [256, 456], [256, 390], [256, 323], [323, 256], [389, 256], [456, 256]]
  - shape: The letter L
    boxes: 10
    output: [[142, 56], [142, 123], [142, 189], [142, 256], [142, 323], [142, 389], [142, 456], [218, 456], [294, 456], [370, 456]]
  - shape: The letter T
    boxes: 11
    output: [[256, 456], [256, 389], [256, 323], [256, 256], [256, 189], [256, 123], [256, 56], [189, 56], [123, 56], [389, 56], [323, 56]]
  - shape: The letter H
    boxes: 14
    output: [[123, 56], [123, 125], [123, 246], [123, 318], [123, 387], [123, 456], [389, 56], [389, 125], [389, 246], [389, 318], [389, 387], [389, 456], [212, 246], [300, 246]]
  - shape: The letter E
    boxes: 15
    output: [[380, 56], [297, 56], [215, 56], [132, 56], [132, 119], [132, 183], [132, 246], [132, 312], [132, 375], [132, 456], [215, 456], [297, 456], [380, 456], [285, 246], [208, 246]]
  - shape: The letter A
    boxes: 14
    output: [[104, 456], [132, 380], [161, 323], [224, 323], [288, 323], [351, 323], [380, 380], [408, 456], [256, 56], [233, 115], [211, 175], [188, 234], [313, 204], [290, 145]]
  - shape: The letter O
    boxes: 12
    output: [[104, 294], [134, 383], [201, 448], [294, 456], [369, 400], [405, 312], [408, 218], [378, 129], [311, 64], [218, 56], [143, 112], [107, 200]]
  - shape: A heart
    boxes: 16
    output: [[256, 437], [298, 371], [358, 318], [416, 263], [454, 194], [437, 119], [371, 77], [296, 95], [256, 162], [216, 96], [141, 77], [75, 118], [58, 194], [96, 263], [154, 318], [213, 371]]
