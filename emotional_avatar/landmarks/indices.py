"""Named FaceMesh v1 landmark indices ("right" = the subject's right, on the image's left in a photo)."""

RIGHT_EYE_OUTER, RIGHT_EYE_INNER, RIGHT_EYE_UPPER, RIGHT_EYE_LOWER = 33, 133, 159, 145
LEFT_EYE_OUTER, LEFT_EYE_INNER, LEFT_EYE_UPPER, LEFT_EYE_LOWER = 263, 362, 386, 374
RIGHT_BROW_INNER, RIGHT_BROW_MID, RIGHT_BROW_OUTER = 107, 105, 70
LEFT_BROW_INNER, LEFT_BROW_MID, LEFT_BROW_OUTER = 336, 334, 300
RIGHT_CHEEK, LEFT_CHEEK = 50, 280            # on the cheekbone, below the eye
RIGHT_NOSE_WING, LEFT_NOSE_WING = 129, 358   # alae
NOSE_TIP, NOSE_ROOT, NOSE_BOTTOM = 1, 168, 2
MOUTH_RIGHT, MOUTH_LEFT = 61, 291
UPPER_LIP_OUTER, UPPER_LIP_INNER, LOWER_LIP_INNER, LOWER_LIP_OUTER = 0, 13, 14, 17
CHIN, FOREHEAD = 152, 10
RIGHT_FACE_EDGE, LEFT_FACE_EDGE = 234, 454

#: points that move little with expression (forehead, nose bridge, temples, eye corners, nose tip):
#: the similarity fit to the neutral uses only these, so a smile or a brow raise is not mistaken for head motion
RIGID = (10, 151, 9, 8, 168, 6, 197, 195, 5, 4, 1, 33, 133, 263, 362, 127, 356, 234, 454, 21, 251, 98, 327)
