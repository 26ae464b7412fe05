# One connected corroded region in an inspection image (pixels).
uint32 x                        # bounding box, left column
uint32 y                        # bounding box, top row
uint32 width
uint32 height
uint32 area_px                  # pixels in the region
float32 area_fraction           # area_px / image pixels
