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
    output: [[83, 356], [125, 283], [168, 209], [210, 136], [298, 129], [256, 56], [341, 203], [383, 276], [344, 356], [260, 356], [175, 356], [429, 356]]
  - shape: A square
    boxes: 16
    output: [[56, 56], [154, 56], [253, 56], [351, 56], [456, 56], [456, 154], [456, 253], [456, 351], [456, 456], [358, 456], [259, 456], [161, 456], [56, 456], [56, 358], [56, 259], [56, 161]]
  - shape: A rectangle
    boxes: 14
    output: [[56, 136], [56, 216], [56, 296], [56, 376], [136, 376], [216, 376], [296, 376], [376, 376], [456, 376], [456, 296], [456, 216], [456, 136], [376, 136], [216, 136]]
  - shape: A horizontal line
    boxes: 8
    output: [[56, 256], [113, 256], [169, 256], [226, 256], [283, 256], [339, 256], [396, 256], [456, 256]]
  - shape: A plus sign
    boxes: 13
    output: [[56, 256], [122, 256], [188, 256], [254, 256], [320, 256], [386, 256], [456, 256], [256, 56], [256, 122], [256, 188], [256, 322], [256, 388], [256, 456]]
  - shape: The letter L
    boxes: 10
    output: [[142, 56], [142, 122], [142, 188], [142, 254], [142, 320], [142, 385], [142, 456], [209, 456], [276, 456], [370, 456]]
  - shape: The letter T
    boxes: 11
    output: [[256, 456], [256, 389], [256, 323], [256, 256], [256, 189], [256, 123], [256, 56], [189, 56], [123, 56], [389, 56], [323, 56]]
  - shape: The letter H
    boxes: 14
    output: [[123, 56], [123, 125], [123, 246], [123, 316], [123, 385], [123, 456], [389, 56], [389, 125], [389, 246], [389, 316], [389, 385], [389, 456], [193, 246], [264, 246]]
  - shape: The letter E
    boxes: 15
    output: [[380, 56], [261, 56], [197, 56], [132, 56], [132, 119], [132, 182], [132, 246], [132, 309], [132, 372], [132, 456], [197, 456], [261, 456], [380, 456], [285, 246], [197, 246]]
  - shape: The letter A
    boxes: 14
    output: [[104, 456], [132, 381], [161, 323], [224, 323], [286, 323], [351, 323], [380, 381], [408, 456], [256, 56], [234, 115], [211, 174], [189, 233], [312, 204], [290, 145]]
  - shape: The letter O
    boxes: 12
    output: [[104, 291], [133, 381], [200, 447], [294, 456], [368, 401], [404, 316], [408, 221], [379, 131], [312, 65], [218, 56], [144, 111], [108, 196]]
  - shape: A heart
    boxes: 16
    output: [[256, 437], [214, 372], [155, 319], [98, 265], [59, 198], [73, 121], [138, 78], [215, 95], [256, 162], [297, 95], [374, 78], [439, 121], [453, 198], [414, 265], [357, 319], [298, 372]]
