/* bumpy.sl - bump mapping: the normal of the surface as if it were moved along its normal by
 * Km times a float texture (the bump map) at (s,t); the surface itself stays where it is.
 * Written from RISpec 3.2 Appendix A (A.5, "Bumpy shader"), whose version moves P as well:
 * here only N changes, as a bump shader's should (use a displacement shader to move P).
 */

displacement
bumpy(
    float Km = 1;
    string texturename = "")
{
    float amp = Km * float texture(texturename, s, t);

    N = calculatenormal(P + amp * normalize(N));
}
