/* background.sl - fills what the scene leaves uncovered with a colour.
 * Written from RISpec 3.2 Appendix A (A.6, "Background imager").
 */

imager
background(
    color background = 1)
{
    Ci += (1 - alpha) * background;
    Oi = 1;
    alpha = 1;
}
